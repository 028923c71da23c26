# Scenario 7 (report 6.2: "extending the vortex logic to account for the velocity vector of
# moving obstacles"): scenario 3's vehicle and method in a square crossed by six other walkers
# (1.8 m tall cylinders walking back and forth across the person's way, at 0.6-1.1 m/s). The
# beams see them; the avoidance uses their velocity to pass behind them and to start avoiding an
# approaching one early. The person is seen only by the camera-like detector (whom the walkers
# can hide) and followed through the tracker, never from the truth.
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
  initial_position_m: [-1.2, 0.0, 1.5]   # in the air at the follow pose: the camera sees the person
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
  # Each beam a 27 degree cone, as a VL53L1X sees: a walker between two beam axes is still seen
  # (a single ray per beam misses a 0.3 m walker at 1.3 m, and the vehicle walked into one).
  beam_fov_rad: 0.47
  beam_rays: 5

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
  moving_obstacles: true
  moving_lookahead_s: 0.6

world:
  resolution: 0.05
  obstacles:
    - {type: cylinder, center: [6.5, 2.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.5, -2.0], radius: 0.3, height: 3.0}
  # The crowd: back and forth across the walk, from well outside the planner's bounds.
  walkers:
    - {radius: 0.3, height: 1.8, speed: 0.8, waypoints: [[4.5, -4.0], [4.5, 4.0]], start: 3.0}
    - {radius: 0.3, height: 1.8, speed: 1.0, waypoints: [[7.5, 4.0], [7.5, -4.0]], start: 6.0}
    - {radius: 0.3, height: 1.8, speed: 0.6, waypoints: [[10.0, -4.0], [10.0, 4.0]], start: 9.0}
    - {radius: 0.3, height: 1.8, speed: 1.1, waypoints: [[12.5, 4.0], [12.5, -4.0]], start: 12.0}
    - {radius: 0.3, height: 1.8, speed: 0.9, waypoints: [[15.5, -4.0], [15.5, 4.0]], start: 14.0}
    - {radius: 0.3, height: 1.8, speed: 0.7, waypoints: [[19.0, 4.0], [16.0, -4.0]], start: 16.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  detector: uav_detector
  tracker: uav_tracker
  dynamics: uav_dynamics
