# Counterfactual: the flight starts with the charge at the reserve. Nothing is safe any more
# (not even landing below, which needs the landing reserve), so the parachute.
scenario: 1
name: s1000-nowhere-safe
model: ../model.fml.yaml
monitors: ../monitors.c2po
world: [../world/field.geojson, ../world/fence.geojson, ../world/others.f3548.json, ../mission.plan]
aircraft: ../aircraft.yaml
start: {waypoint: 0, soc: 0.12}
sim: {dt_s: 0.1, duration_s: 900, seed: 1}
search: {mode: first}
faults: []
