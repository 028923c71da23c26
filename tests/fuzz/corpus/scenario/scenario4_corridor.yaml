# Scenario 4 (report section 5.4): a corridor. Two walls 8 m long leave 2.4 m of free width; the
# target walks through, the drone must stay inside while its E and W beams see both walls.
# Avoidance gains from the report's scenario 4 table, every heuristic on.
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
  seed: 5678
  speed: 0.8
  radius: 0.45
  plan_time: 5.0
  bezier_strength: 0.25
  bounds: [-3.0, 25.0, -5.0, 5.0]
  start_delay: 2.0

controller:
  follow_distance: 1.2
  setpoint: trail     # fly where the person walked (see README); the report: heading
  height: 1.5
  max_tilt: 0.6
  tracking_attenuation: 0.5

sensors:
  range: 1.6
  self_radius: 0.35

avoidance:
  repulsive_gain: 0.8
  vortex_gain: 0.4
  influence: 1.2
  drone_radius: 0.35
  min_distance: 0.25
  smoothing: true
  smoothing_factor: 0.2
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
  obstacles:
    # The corridor: inner faces at y = +-1.2 m, so the free width is 2.4 m.
    - {type: wall, from: [5.0, 1.3], to: [13.0, 1.3], thickness: 0.2, height: 3.0}
    - {type: wall, from: [5.0, -1.3], to: [13.0, -1.3], thickness: 0.2, height: 3.0}
    # Funnel walls guide the path into the corridor instead of around it.
    - {type: wall, from: [5.0, 1.3], to: [5.0, 5.0], thickness: 0.2, height: 3.0}
    - {type: wall, from: [5.0, -1.3], to: [5.0, -5.0], thickness: 0.2, height: 3.0}
    # One pillar near the exit to make the drone correct inside the passage.
    - {type: cylinder, center: [10.0, 0.6], radius: 0.2, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
