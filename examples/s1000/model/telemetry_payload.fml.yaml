# Telemetry radio to the ground station, and the survey payload.
components:
  - id: telemetry
    components:
      - id: radio
        faults:
          - {id: link_loss, prior: 1.0e-3}
          - {id: antenna_damage, prior: 2.0e-4, partial: true}
        anomalies:
          - {id: no_link, causes: [link_loss], delay_s: [0, 3]}
          - {id: weak_signal, causes: [antenna_damage]}
        effects:
          - {id: link_degraded, function: communication, impact: degraded, causes: [weak_signal]}
  - id: payload
    components:
      - id: camera
        faults: [{id: failed, prior: 1.0e-3}]
        anomalies: [{id: no_heartbeat, causes: [failed], delay_s: [0, 2]}]
      - id: gimbal
        faults: [{id: jammed, prior: 5.0e-4}]
        anomalies: [{id: pointing_error, causes: [jammed]}]
