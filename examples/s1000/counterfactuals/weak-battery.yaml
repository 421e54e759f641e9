# Counterfactual: the pack is weak (a third of its capacity left when the LIDAR fails): no pad
# is within reach with the landing reserve, so the aircraft lands where it is.
scenario: 1
name: s1000-weak-battery
model: ../model.fml.yaml
monitors: ../monitors.c2po
world: [../world/field.geojson, ../world/fence.geojson, ../world/others.f3548.json, ../mission.plan]
aircraft: ../aircraft.yaml
start: {waypoint: 0, soc: 0.95}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults:
  - {at_s: 100, kind: battery_weak, capacity_factor: 0.3, resistance_factor: 1.5}
  - {at_s: 120, sensor: lidar, kind: stuck, value: 2.05}
