# Counterfactual: a spare LIDAR in the model. The recovery switches to it and the survey goes on.
scenario: 1
name: s1000-two-lidars
model: two-lidars.fml.yaml
monitors: ../monitors.c2po
world: [../world/field.geojson, ../world/fence.geojson, ../world/others.f3548.json, ../mission.plan]
aircraft: ../aircraft.yaml
start: {waypoint: 0, soc: 0.95}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults:
  - {at_s: 120, sensor: lidar, kind: stuck, value: 2.05}
