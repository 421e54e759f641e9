# Counterfactual: while the diversion is flown, UTM reserves a volume for another aircraft
# across its route: the DM makes a new plan that avoids it.
scenario: 1
name: s1000-route-reserved
model: ../model.fml.yaml
monitors: ../monitors.c2po
world: [../world/field.geojson, ../world/fence.geojson, ../world/others.f3548.json, ../mission.plan]
aircraft: ../aircraft.yaml
start: {waypoint: 0, soc: 0.95}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults:
  - {at_s: 120, sensor: lidar, kind: stuck, value: 2.05}
messages:
  - {at_s: 190, kind: reserve_volumes, file: across-east-route.f3548.json}
