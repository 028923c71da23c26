# Scenario 6 (report 6.2: "replacing the ground-truth position data ... with an onboard computer
# vision module"): the person is seen only by a camera-like detector (20 Hz, 50 ms latency,
# noise, false detections) and followed through a tracker. Past each of two doors the person turns
# at once behind a wall, which hides them from the vehicle still before the door: the track
# is lost, the controller predicts and then holds, and the person is reacquired as the vehicle
# comes round the corner.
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

tracker:
  # An occlusion shorter than a second would never count as lost at the default; the
  # controller's failsafe predicts after 0.25 s either way (controller.target_timeout).
  lost_timeout_s: 0.3

world:
  resolution: 0.05
  # Two walls across the walk, each with a 1.3 m door near one side: past each door the person
  # turns along the wall's far face, where the wall hides them from the vehicle still behind it.
  obstacles:
    - {type: wall, from: [6.0, -2.6], to: [6.0, -1.75], thickness: 0.3, height: 3.0}
    - {type: wall, from: [6.0, -0.45], to: [6.0, 2.6], thickness: 0.3, height: 3.0}
    - {type: wall, from: [12.0, -2.6], to: [12.0, 0.45], thickness: 0.3, height: 3.0}
    - {type: wall, from: [12.0, 1.75], to: [12.0, 2.6], thickness: 0.3, height: 3.0}
    - {type: box, center: [7.9, -1.2, 1.5], size: [0.6, 2.8, 3.0]}
    - {type: box, center: [13.9, 1.2, 1.5], size: [0.6, 2.8, 3.0]}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  detector: uav_detector
  tracker: uav_tracker
  dynamics: uav_dynamics
