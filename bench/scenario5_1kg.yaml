# Scenario 5's 25 runs (bench/scenario5_seeds.yaml) with its earlier 1 kg vehicle in place of the
# Hummingbird preset: the same 5 ms lag, drag and rotor drag figures, now under RotorPy's laws
# (the lag on the rotor speeds, the drag on the airspeed's norm, the rotor drag at each hub) and
# with RotorPy's translational lift. It tells the laws' part of the change from the airframe's
# (README, "Scenario 5").
name: scenario5_1kg
composed: true
scenarios: [deploy/scenarios/scenario5_realistic.yaml]
seeds: [1, 2, 3, 4, 5]
variants:
  noise1: &one_kg
    sensors.noise_seed: 1
    wind.seed: 1
    vehicle.preset: none
    vehicle.mass_kg: 1.0
    vehicle.inertia_kgm2: [0.0123, 0.0123, 0.0224]
    vehicle.arm_length_m: 0.2
    vehicle.max_motor_thrust_n: 6.0
    vehicle.rotor_radius_m: 0.0635
    vehicle.motor_time_constant_s: 0.005
    vehicle.drag_quadratic: [0.005, 0.005, 0.01]
    vehicle.rotor_drag_kd: 1.19e-4
    vehicle.rotor_drag_kz: 2.32e-4
    vehicle.translational_lift_kh: 3.39e-3
  noise2: {<<: *one_kg, sensors.noise_seed: 2, wind.seed: 2}
  noise3: {<<: *one_kg, sensors.noise_seed: 3, wind.seed: 3}
  noise4: {<<: *one_kg, sensors.noise_seed: 4, wind.seed: 4}
  noise5: {<<: *one_kg, sensors.noise_seed: 5, wind.seed: 5}
