# Scenario 1 (report section 5.1), straight-line target, no obstacles.
# The target walks a straight line at 30 degrees; the drone starts on the side, below and behind it.
run:
  duration_s: 30.0
  rate_hz: 100.0
  mode: lockstep
  settle_s: 5.0
  seed: 5678

vehicle:
  mass_kg: 1.0
  inertia_kgm2: [0.0123, 0.0123, 0.0224]
  arm_length_m: 0.2
  thrust_coefficient: 1.0e-5
  torque_coefficient: 1.6e-7
  max_motor_thrust_n: 6.0
  radius_m: 0.35
  initial_position_m: [-2.0, 0.5, 0.2]
  initial_yaw_rad: 0.0

target:
  type: line
  start: [0.0, 0.0]
  heading: 0.5236      # [rad] 30 degrees
  goal: [20.8, 12.0]   # on the line: where the planner walks when it plays the target role
  bounds: [-5.0, 25.0, -5.0, 15.0]
  speed: 0.8          # [m/s] along the path

controller:
  follow_distance: 1.2
  height: 1.5
  lateral_offset: 0.0
  max_tilt: 0.6

services:
  dynamics: uav_dynamics
  target: uav_target_scripted
  controller: uav_controller
  recorder: uav_recorder
