# Scenario 8 (report 6.2: "narrow corridors and doorways, where repulsive forces from opposite
# walls may cancel each other out"): scenario 3's vehicle and method, the person walking through
# two 1.3 m doors in walls across the walk (0.3 m to each jamb from the drone's 0.35 m radius when
# centred). The avoidance's adaptive influence radius shrinks d0 between opposite walls and drops
# the vortex there, so the vehicle passes each door behind the person without swinging from jamb
# to jamb. The issue's target: the lateral velocity changes sign at most twice in each door, and
# the peak distance stays at most 2.0 m.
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
  adaptive_influence: true
  adaptive_margin_m: 0.15

world:
  resolution: 0.05
  # A wall across the whole walkable width (|y| <= 2.6 m) with a 1.3 m door on the walk's axis,
  # then a 1.3 m passage 2.5 m long between two blocks: opposite walls on both sides all along.
  obstacles:
    - {type: wall, from: [8.0, -2.6], to: [8.0, -0.65], thickness: 0.2, height: 3.0}
    - {type: wall, from: [8.0, 0.65], to: [8.0, 2.6], thickness: 0.2, height: 3.0}
    - {type: box, center: [15.25, -1.625, 1.5], size: [2.5, 1.95, 3.0]}
    - {type: box, center: [15.25, 1.625, 1.5], size: [2.5, 1.95, 3.0]}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
