# Scenario 5 (every effect of report 6.2 on, flying on the EKF) over planner seeds 1..5 and noise
# seeds 1..5: 25 runs, each with its own path (target.seed, run.seed) and its own draws of the
# sensor noise and the gusts (sensors.noise_seed, wind.seed). The issue's targets: 0 crashes,
# peak distance at most 1.8 m, minimum clearance at least 0.1 m. Results: README, "Scenario 5".
name: scenario5_seeds
composed: true
scenarios: [deploy/scenarios/scenario5_realistic.yaml]
seeds: [1, 2, 3, 4, 5]
variants:
  noise1: {sensors.noise_seed: 1, wind.seed: 1}
  noise2: {sensors.noise_seed: 2, wind.seed: 2}
  noise3: {sensors.noise_seed: 3, wind.seed: 3}
  noise4: {sensors.noise_seed: 4, wind.seed: 4}
  noise5: {sensors.noise_seed: 5, wind.seed: 5}
