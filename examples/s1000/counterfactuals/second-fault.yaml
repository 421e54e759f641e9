# Counterfactual: during the diversion the GPS loses its fix (a second fault): the DM, still
# active, makes a new plan for what the aircraft can still do.
scenario: 1
name: s1000-second-fault
model: ../model.fml.yaml
monitors: ../monitors.c2po
world: [../world/field.geojson, ../world/fence.geojson, ../world/others.f3548.json, ../mission.plan]
aircraft: ../aircraft.yaml
start: {waypoint: 0, soc: 0.95}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults:
  - {at_s: 120, sensor: lidar, kind: stuck, value: 2.05}
  - {at_s: 200, sensor: gps, kind: dropout}
