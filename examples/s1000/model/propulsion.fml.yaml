# Propulsion: eight ESC + motor pairs on one bus from the main battery.
components:
  - id: propulsion
    description: eight arms, each an ESC driving a motor and propeller
    ports: {in: [bus, commands]}
    effects:
      # A sagging bus leaves less thrust reserve on every arm.
      - {id: thrust_reserve_reduced, function: propulsion, impact: degraded, causes: [in.bus]}
    components:
      - id: esc1
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor1
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc2
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor2
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc3
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor3
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc4
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor4
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc5
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor5
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc6
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor6
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc7
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor7
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
      - id: esc8
        ports: {in: [power, command], out: [phase]}
        faults: [{id: failed, prior: 1.0e-4}]
        anomalies: [{id: no_drive, causes: [failed]}]
        outputs: [{port: phase, causes: [no_drive]}]
      - id: motor8
        ports: {in: [phase]}
        faults: [{id: failed, prior: 2.0e-4, description: winding or bearing failure}]
        anomalies: [{id: no_thrust, causes: [failed, in.phase], delay_s: [0, 0.2]}]
    connections:
      - {from: in.bus, to: esc1.power}
      - {from: in.commands, to: esc1.command}
      - {from: esc1.phase, to: motor1.phase}
      - {from: in.bus, to: esc2.power}
      - {from: in.commands, to: esc2.command}
      - {from: esc2.phase, to: motor2.phase}
      - {from: in.bus, to: esc3.power}
      - {from: in.commands, to: esc3.command}
      - {from: esc3.phase, to: motor3.phase}
      - {from: in.bus, to: esc4.power}
      - {from: in.commands, to: esc4.command}
      - {from: esc4.phase, to: motor4.phase}
      - {from: in.bus, to: esc5.power}
      - {from: in.commands, to: esc5.command}
      - {from: esc5.phase, to: motor5.phase}
      - {from: in.bus, to: esc6.power}
      - {from: in.commands, to: esc6.command}
      - {from: esc6.phase, to: motor6.phase}
      - {from: in.bus, to: esc7.power}
      - {from: in.commands, to: esc7.command}
      - {from: esc7.phase, to: motor7.phase}
      - {from: in.bus, to: esc8.power}
      - {from: in.commands, to: esc8.command}
      - {from: esc8.phase, to: motor8.phase}
