# Power: main and backup battery, two regulators for the avionics (either one suffices).
components:
  - id: power
    description: flight batteries and avionics regulators
    ports: {out: [motor_bus, rail_a, rail_b]}
    components:
      - id: main_battery
        description: 6S LiPo flight battery feeding the ESC bus
        ports: {out: [output]}
        faults:
          - {id: weak, prior: 2.0e-3, partial: true, description: reduced capacity and higher internal resistance}
          - {id: overheat, prior: 5.0e-4, partial: true}
        anomalies:
          - {id: voltage_sag, causes: [weak], delay_s: [0, 2]}
          - {id: capacity_fade, causes: [weak], delay_s: [20, 90]}
          - {id: high_temperature, causes: [overheat], delay_s: [5, 30]}
        effects:
          - {id: supply_reduced, function: power_supply, impact: degraded, causes: [voltage_sag, capacity_fade]}
        outputs:
          - {port: output, causes: [voltage_sag]}
      - id: backup_battery
        description: small reserve battery behind the power switch
        faults: [{id: depleted, prior: 1.0e-3, partial: true}]
        anomalies: [{id: low_charge, causes: [depleted]}]
      - id: regulator_a
        ports: {out: [rail]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_output, causes: [failed], delay_s: [0, 0.5]}]
        outputs: [{port: rail, causes: [no_output]}]
      - id: regulator_b
        ports: {out: [rail]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_output, causes: [failed], delay_s: [0, 0.5]}]
        outputs: [{port: rail, causes: [no_output]}]
    connections:
      - {from: main_battery.output, to: out.motor_bus}
      - {from: regulator_a.rail, to: out.rail_a}
      - {from: regulator_b.rail, to: out.rail_b}
