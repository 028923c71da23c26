# Scenario 9 (many vehicles): a team of three drones, each following its own person across a
# field of pillars. The three people walk side by side lanes that overlap, on paths RRT-Connect
# plans through the pillars; each drone follows its person 1.2 m behind and 1.5 m above, and
# avoids the pillars and the other drones, which its beams see like any obstacle. A contact
# between two drones is a crash.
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
  - id: 1
    initial_position_m: [-1.6, -3.0, 0.2]
    target: {start: [0.0, -3.0], goal: [22.0, -3.0], bounds: [-3.0, 25.0, -5.6, -0.8]}
  - id: 2
    initial_position_m: [-1.6, 0.0, 0.2]
    target: {start: [0.0, 0.0], goal: [22.0, 0.0], bounds: [-3.0, 25.0, -2.2, 2.2]}
  - id: 3
    initial_position_m: [-1.6, 3.0, 0.2]
    target: {start: [0.0, 3.0], goal: [22.0, 3.0], bounds: [-3.0, 25.0, 0.8, 5.6]}

world:
  resolution: 0.05
  # Pillars across the three lanes (|y| <= 5.6 m): each person weaves among them, and the lanes
  # overlap, so two drones may meet between two pillars.
  obstacles:
    - {type: cylinder, center: [4.0, -4.2], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [4.2, -1.5], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [4.0, 1.4], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [4.3, 4.3], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [7.2, -2.9], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [7.0, 0.1], radius: 0.4, height: 3.0}
    - {type: cylinder, center: [7.3, 2.9], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.2, -4.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.0, -1.4], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [10.3, 1.5], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [10.1, 4.2], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [13.2, -2.8], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [13.0, 0.2], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [13.3, 3.0], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.1, -4.1], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [16.0, -1.3], radius: 0.3, height: 3.0}
    - {type: cylinder, center: [16.2, 1.6], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [16.0, 4.3], radius: 0.3, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
