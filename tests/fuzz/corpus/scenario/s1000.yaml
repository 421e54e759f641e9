# The paper's Section 6 test flight, in simulation: the S1000+ flies its survey meander at 4 m
# AGL in its own operating volume; at t = 120 s the LIDAR gets stuck. Nothing below says what
# should happen next — the monitors, the diagnosis and the Decision Maker work it out from the
# model and the world. Format: docs/formats/scenario.md.
scenario: 1
name: s1000-lidar-stuck
model: model.fml.yaml
monitors: monitors.c2po
world: [world/field.geojson, world/fence.geojson, world/others.f3548.json, mission.plan]
aircraft: aircraft.yaml
start: {waypoint: 0, soc: 0.95}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults:
  # The LIDAR freezes on the return it took off a ~2 m bush just before (as in make_trace.py).
  - {at_s: 120, sensor: lidar, kind: stuck, value: 2.05}
