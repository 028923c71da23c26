# The follow-with-avoidance benchmark: 100 generated worlds (25 per family) x 3 variants, each
# run 40 s in lockstep, composed. `tools/sweep bench/follow100.yaml` flies it here (resumable);
# add --slurm to submit it as an array job. Results and wall time: README, "Benchmark".
name: follow100
duration_s: 40
composed: true
worlds:
  - {family: forest, count: 25, first_seed: 1, params: {density: 0.12}}
  - {family: corridor, count: 25, first_seed: 1, params: {width: 2.0, turns: 2}}
  - {family: doorways, count: 25, first_seed: 1, params: {doors: 3, gap: 1.3}}
  - {family: clutter, count: 25, first_seed: 1, params: {density: 0.10}}
seeds: [5678]
variants:
  # The report's method as scenario 3 flies it: every heuristic on, the trail setpoint.
  method: {}
  # The same without any heuristic: scenario 2's classical field and gains.
  no_heuristics:
    avoidance.repulsive_gain: 0.4
    avoidance.vortex_gain: 0.25
    avoidance.shaping: false
    avoidance.smoothing: false
    avoidance.saturation: false
    avoidance.damping: false
    avoidance.blending: false
    avoidance.hysteresis: false
  # The method with the report's own setpoint: behind the person along their heading.
  heading: {controller.setpoint: heading}
