# Ten vehicles in one lockstep run, for speed (bench/vehicles10.yaml, tools/bench): ten drones
# follow ten people across scenario 9's pillar field, widened to ten lanes 1.5 m apart, each
# person's lane overlapping its neighbours'. The recorder writes no CSV (run.mcap only).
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
  - {id: 1, initial_position_m: [-1.6, -6.75, 0.2], target: {start: [0.0, -6.75], goal: [22.0, -6.75], bounds: [-3.0, 25.0, -8.05, -5.45]}}
  - {id: 2, initial_position_m: [-1.6, -5.25, 0.2], target: {start: [0.0, -5.25], goal: [22.0, -5.25], bounds: [-3.0, 25.0, -6.55, -3.95]}}
  - {id: 3, initial_position_m: [-1.6, -3.75, 0.2], target: {start: [0.0, -3.75], goal: [22.0, -3.75], bounds: [-3.0, 25.0, -5.05, -2.45]}}
  - {id: 4, initial_position_m: [-1.6, -2.25, 0.2], target: {start: [0.0, -2.25], goal: [22.0, -2.25], bounds: [-3.0, 25.0, -3.55, -0.95]}}
  - {id: 5, initial_position_m: [-1.6, -0.75, 0.2], target: {start: [0.0, -0.75], goal: [22.0, -0.75], bounds: [-3.0, 25.0, -2.05, 0.55]}}
  - {id: 6, initial_position_m: [-1.6, 0.75, 0.2], target: {start: [0.0, 0.75], goal: [22.0, 0.75], bounds: [-3.0, 25.0, -0.55, 2.05]}}
  - {id: 7, initial_position_m: [-1.6, 2.25, 0.2], target: {start: [0.0, 2.25], goal: [22.0, 2.25], bounds: [-3.0, 25.0, 0.95, 3.55]}}
  - {id: 8, initial_position_m: [-1.6, 3.75, 0.2], target: {start: [0.0, 3.75], goal: [22.0, 3.75], bounds: [-3.0, 25.0, 2.45, 5.05]}}
  - {id: 9, initial_position_m: [-1.6, 5.25, 0.2], target: {start: [0.0, 5.25], goal: [22.0, 5.25], bounds: [-3.0, 25.0, 3.95, 6.55]}}
  - {id: 10, initial_position_m: [-1.6, 6.75, 0.2], target: {start: [0.0, 6.75], goal: [22.0, 6.75], bounds: [-3.0, 25.0, 5.45, 8.05]}}

world:
  resolution: 0.05
  # Pillars across the ten lanes.
  obstacles:
    - {type: cylinder, center: [4.0, -7.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.2, -4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.0, -1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.2, 1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.0, 4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.2, 7.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.0, -5.6], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.2, -2.8], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.0, -0.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.2, 2.8], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.0, 5.6], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.0, -7.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.2, -4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.0, -1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.2, 1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.0, 4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.2, 7.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.0, -5.6], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.2, -2.8], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.0, -0.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.2, 2.8], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.0, 5.6], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.0, -7.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.2, -4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.0, -1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.2, 1.4], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.0, 4.2], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.2, 7.0], radius: 0.3, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
