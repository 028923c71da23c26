# Scenario 3 (report section 5.3): obstacles, with every heuristic of section 4 on (distance
# shaping, smoothing, saturation, damping, blending, hysteresis). The target walks a path that
# RRT-Connect plans through a cluster of cylinders and boxes; the drone follows it and slides
# around what its beams see. Avoidance parameters from the report's scenario 3 table.
run:
  duration_s: 40.0
  rate_hz: 100.0
  mode: lockstep
  settle_s: 5.0
  seed: 5678

vehicle:
  mass_kg: 1.0
  inertia_kgm2: [0.0123, 0.0123, 0.0224]
  arm_length_m: 0.2
  max_motor_thrust_n: 6.0
  radius_m: 0.35
  initial_position_m: [-1.6, 0.3, 0.2]
  initial_yaw_rad: 0.0

target:
  type: planner
  start: [0.0, 0.0]
  goal: [22.0, 0.0]
  seed: 5678          # the report's fixed seed (section 3.6)
  speed: 0.8          # [m/s]
  radius: 0.55        # [m] the person's bounding radius checked against the voxels
  plan_time: 5.0
  bezier_strength: 0.25
  bounds: [-3.0, 25.0, -2.6, 2.6]
  start_delay: 2.0

controller:
  follow_distance: 1.2
  setpoint: trail     # fly where the person walked (see README); the report: heading
  height: 1.5
  max_tilt: 0.6
  tracking_attenuation: 0.5

sensors:
  range: 1.6          # [m] beam length from the centre: influence + drone radius = 1.55, +5 cm
  self_radius: 0.35

avoidance:
  repulsive_gain: 0.7
  vortex_gain: 0.7
  influence: 1.2      # [m] d0 on the surface clearance
  drone_radius: 0.35
  min_distance: 0.25
  smoothing: true
  smoothing_factor: 0.4
  saturation: true
  max_force: 1.0
  damping: true
  damping_gain: 0.7
  blending: true
  d_on: 0.6
  d_off: 1.0
  d_soft: 0.4
  hysteresis: true

world:
  resolution: 0.05
  # A field of pillars and boxes across the whole walkable width (the planner's bounds are
  # |y| <= 2.6 m), so the planned path has to weave among them.
  obstacles:
    - {type: cylinder, center: [4.0, -1.6], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [4.0, 0.5], radius: 0.3, height: 3.0}
    - {type: box, center: [6.5, -0.5, 1.5], size: [0.6, 0.6, 3.0], yaw: 0.4}
    - {type: cylinder, center: [6.8, 1.7], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [9.0, -1.7], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [9.2, 0.4], radius: 0.4, height: 3.0}
    - {type: box, center: [11.6, -0.6, 1.5], size: [0.8, 0.5, 3.0], yaw: 0.0}
    - {type: cylinder, center: [11.8, 1.6], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [14.2, -1.4], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [14.0, 0.7], radius: 0.3, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
