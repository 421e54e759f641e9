# Counterfactual model: the S1000+ of ../model.fml.yaml with a second downward LIDAR as a cold
# spare, and the recovery that switches the precision altitude over to it. Everything else is
# the same model (the same files are included).
fml: 1
system: s1000_two_lidars
description: DJI S1000+ with a spare LIDAR (counterfactual of the paper's case study)
modes: [ground, auto, manual, land]

include:
  - ../model/power.fml.yaml
  - ../model/propulsion.fml.yaml
  - ../model/autopilot.fml.yaml
  - ../model/telemetry_payload.fml.yaml
  - ../model/tests.fml.yaml
  - ../model/system.fml.yaml

components:
  - id: spare_lidar
    description: second downward LIDAR, powered up when the first one is switched out

recoveries:
  - id: switch_to_spare_lidar
    description: take the precision altitude from the spare LIDAR
    trigger: [autopilot.lidar.stuck, autopilot.lidar.dropout]
    requires: {mode: [auto]}
    restores: [precision_altitude]
    once: true
