# Scenarios 9 (a team: three drones, three people, a pillar field) and 10 (three drones in
# formation behind one person) over seeds 1..5 (each run's target.seed, so every person's
# planned path, and run.seed), composed. The issue's target: 0 crashes and 0 drone-drone
# contacts in each. Results: README, "Many vehicles".
name: team
composed: true
scenarios: [deploy/scenarios/scenario9_team.yaml, deploy/scenarios/scenario10_formation.yaml]
seeds: [1, 2, 3, 4, 5]
