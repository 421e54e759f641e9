# DJI S1000+ octocopter: the fault model of the paper's case study (Figures 3-6).
# Root file: the system and its modes. The subsystems are in model/*.fml.yaml; the variables,
# the wiring between the subsystems, the functional decomposition, impacts, refinements and
# recoveries in model/system.fml.yaml (so that a variant, e.g. counterfactuals/, can include it).
# Check it with `haven model check examples/s1000/model.fml.yaml`.
fml: 1
system: s1000
description: DJI S1000+ survey octocopter with a Pixhawk flight controller (NASA AOS case study)
modes: [ground, auto, manual, land]     # ground (disarmed) is the initial mode

include:
  - model/power.fml.yaml
  - model/propulsion.fml.yaml
  - model/autopilot.fml.yaml
  - model/telemetry_payload.fml.yaml
  - model/tests.fml.yaml
  - model/system.fml.yaml

