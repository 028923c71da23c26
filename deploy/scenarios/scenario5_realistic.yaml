# Scenario 5 (report 6.2, beyond the ideal plant and ideal sensing): scenario 3's world and
# method with every effect on. The plant: RotorPy's AscTec Hummingbird (vehicle.preset: its
# mass, inertia, arm, rotor coefficients and limits, a 5 ms lag on the rotor speeds, parasitic
# and rotor drag, translational lift; docs/ARCHITECTURE.md, "The plant") and the ground effect; a
# 3 m/s crosswind with Dryden gusts of sigma 1 m/s.
# The sensing: a 200 Hz IMU with white noise and bias random walks (PX4's ADIS16448 figures), a
# 20 Hz position fix with 3-5 cm noise measured 50 ms before it arrives, a 50 Hz altimeter, and
# time-of-flight beams (2 cm noise, signal and sigma fails). The controller and the avoidance fly
# on the EKF's estimate (services.estimator), never on the truth.
run:
  duration_s: 40.0
  rate_hz: 200.0      # the IMU's rate; the controller, avoidance and target step at 100 Hz
  mode: lockstep
  settle_s: 5.0
  seed: 5678

vehicle:
  preset: hummingbird   # 0.5 kg, 0.17 m arms, 10 cm rotors up to 1500 rad/s (12.5 N each)
  radius_m: 0.35        # the clearance radius: rotor tips at 0.27 m, plus a margin
  initial_position_m: [-1.6, 0.3, 0.2]
  initial_yaw_rad: 0.0
  ground_effect: true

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
  rate_hz: 100.0

controller:
  follow_distance: 1.2
  setpoint: trail     # fly where the person walked (see README); the report: heading
  height: 1.5
  max_tilt: 0.6
  tracking_attenuation: 0.5
  rate_hz: 100.0

sensors:
  range: 1.6          # [m] beam length from the centre: influence + drone radius = 1.55, +5 cm
  self_radius: 0.35
  tof: true
  noise_range_sigma: 0.02
  noise_dropout: 0.05
  noise_seed: 1
  imu: true
  position_rate_hz: 20.0
  position_sigma_m: [0.03, 0.03, 0.05]
  position_latency_s: 0.05
  altimeter_rate_hz: 50.0
  altimeter_sigma_m: 0.02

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
  rate_hz: 100.0

wind:
  mean_mps: [0.0, 3.0, 0.0]   # a crosswind, across the walk
  gust_sigma_mps: 1.0
  seed: 1

estimator:
  history_s: 0.5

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
  estimator: uav_estimator
  avoidance: uav_avoidance
  controller: uav_controller
  dynamics: uav_dynamics
