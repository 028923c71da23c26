# Scenarios 6-8 (issue 12: the person seen by a camera-like detector and tracked, walkers, a door
# and a narrow passage) over planner seeds 1..5 x detector seeds 1..5, composed. The issue's
# target: 0 crashes in each.
# Results: README, "Scenarios 6-8".
name: seeing
composed: true
scenarios: [deploy/scenarios/scenario6_occlusion.yaml, deploy/scenarios/scenario7_crowd.yaml,
            deploy/scenarios/scenario8_doorway.yaml]
seeds: [1, 2, 3, 4, 5]
variants:
  det1: {detector.seed: 1}
  det2: {detector.seed: 2}
  det3: {detector.seed: 3}
  det4: {detector.seed: 4}
  det5: {detector.seed: 5}
