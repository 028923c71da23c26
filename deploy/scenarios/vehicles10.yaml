# Ten vehicles in one lockstep run, for speed (tools/bench --scenarios vehicles10): ten drones
# follow ten people along ten lanes 2.5 m apart, each path planned by RRT-Connect within its
# lane, past pillars between the lanes. The recorder writes no CSV (run.mcap only).
run:
  duration_s: 40.0
  rate_hz: 100.0
  mode: lockstep
  settle_s: 5.0
  seed: 5678
  csv: false

vehicle:
  mass_kg: 1.0
  inertia_kgm2: [0.0123, 0.0123, 0.0224]
  arm_length_m: 0.2
  max_motor_thrust_n: 6.0
  radius_m: 0.35

target:
  type: planner
  seed: 1
  speed: 0.8
  radius: 0.55
  plan_time: 5.0
  bezier_strength: 0.25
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

vehicles:
  - {id: 1, initial_position_m: [-1.6, -11.25, 0.2], target: {start: [0.0, -11.25], goal: [22.0, -11.25], bounds: [-3.0, 25.0, -11.85, -10.65]}}
  - {id: 2, initial_position_m: [-1.6, -8.75, 0.2], target: {start: [0.0, -8.75], goal: [22.0, -8.75], bounds: [-3.0, 25.0, -9.35, -8.15]}}
  - {id: 3, initial_position_m: [-1.6, -6.25, 0.2], target: {start: [0.0, -6.25], goal: [22.0, -6.25], bounds: [-3.0, 25.0, -6.85, -5.65]}}
  - {id: 4, initial_position_m: [-1.6, -3.75, 0.2], target: {start: [0.0, -3.75], goal: [22.0, -3.75], bounds: [-3.0, 25.0, -4.35, -3.15]}}
  - {id: 5, initial_position_m: [-1.6, -1.25, 0.2], target: {start: [0.0, -1.25], goal: [22.0, -1.25], bounds: [-3.0, 25.0, -1.85, -0.65]}}
  - {id: 6, initial_position_m: [-1.6, 1.25, 0.2], target: {start: [0.0, 1.25], goal: [22.0, 1.25], bounds: [-3.0, 25.0, 0.65, 1.85]}}
  - {id: 7, initial_position_m: [-1.6, 3.75, 0.2], target: {start: [0.0, 3.75], goal: [22.0, 3.75], bounds: [-3.0, 25.0, 3.15, 4.35]}}
  - {id: 8, initial_position_m: [-1.6, 6.25, 0.2], target: {start: [0.0, 6.25], goal: [22.0, 6.25], bounds: [-3.0, 25.0, 5.65, 6.85]}}
  - {id: 9, initial_position_m: [-1.6, 8.75, 0.2], target: {start: [0.0, 8.75], goal: [22.0, 8.75], bounds: [-3.0, 25.0, 8.15, 9.35]}}
  - {id: 10, initial_position_m: [-1.6, 11.25, 0.2], target: {start: [0.0, 11.25], goal: [22.0, 11.25], bounds: [-3.0, 25.0, 10.65, 11.85]}}

world:
  resolution: 0.05
  # Pillars between the lanes.
  obstacles:
    - {type: cylinder, center: [4.0, -10.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [4.0, -5.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [4.0, 0.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [4.0, 5.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [4.0, 10.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [8.0, -7.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [8.0, -2.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [8.0, 2.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [8.0, 7.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [12.0, -10.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [12.0, -5.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [12.0, 0.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [12.0, 5.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [12.0, 10.00], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [16.0, -7.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [16.0, -2.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [16.0, 2.50], radius: 0.25, height: 3.0}
    - {type: cylinder, center: [16.0, 7.50], radius: 0.25, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
