# Scenario 10 (many vehicles): three drones follow one person in formation through a sparse
# row of pillar gates. Drone 1 flies the report's setpoint, 1.2 m behind and 1.5 m above; drones
# 2 and 3 fly 0.8 m further back and 1.1 m to either side of the walked path. Each avoids the
# pillars and the other drones, which its beams see like any obstacle; a contact between two
# drones is a crash.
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
  start: [0.0, 0.0]
  goal: [22.0, 0.0]
  bounds: [-3.0, 25.0, -0.5, 0.5]
  speed: 0.8
  radius: 0.3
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
  # A wing drone meets pillars its leader's path avoids, and a pillar between two beam axes
  # would go unseen by single rays: each beam sees a cone of 27 degrees (a VL53L1X's).
  beam_fov_rad: 0.47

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
    initial_position_m: [-1.6, 0.0, 0.2]
  - id: 2
    initial_position_m: [-2.4, 1.1, 0.2]
    follows: 1
    formation_m: [0.8, 1.1, 0.0]
  - id: 3
    initial_position_m: [-2.4, -1.1, 0.2]
    follows: 1
    formation_m: [0.8, -1.1, 0.0]

world:
  resolution: 0.05
  # Three gates of two pillars, each narrower than the last, that the formation (2.2 m wide,
  # 2.9 m with the drones' radius) flies through: 5.1, 4.4 and 4.0 m between the pillars'
  # surfaces. The person wanders up to 0.5 m off the line, so in the last gates the wing drones
  # come within the avoidance's influence of the pillars.
  obstacles:
    - {type: cylinder, center: [5.0, 2.9], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [5.0, -2.9], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [10.0, 2.55], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [10.0, -2.55], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [15.0, 2.35], radius: 0.35, height: 3.0}
    - {type: cylinder, center: [15.0, -2.35], radius: 0.35, height: 3.0}
    # A thin post on the line between the second and third gates: the person steps round it, on
    # a side the planner's seed picks, and a wing drone passes it 0.6 m from the walked path.
    - {type: cylinder, center: [12.5, 0.0], radius: 0.1, height: 3.0}

services:
  recorder: uav_recorder
  sensors: uav_sensors
  target: uav_target_planner
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
