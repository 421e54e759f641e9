# Autopilot (Pixhawk running ArduCopter): inertial, heading and altitude sensors and the
# navigation filter that fuses them (Figure 3 shows its altimeter part).
components:
  - id: autopilot
    ports: {in: [power_a, power_b], out: [motor_commands]}
    anomalies:
      # The avionics brown out only when both regulated rails are down (AND): a single
      # regulator failure never reaches it, which is why power_regulation is an OR.
      - {id: brownout, gate: and, causes: [in.power_a, in.power_b]}
    effects:
      - {id: avionics_lost, function: attitude_control, causes: [brownout]}
    outputs:
      - {port: motor_commands, causes: [brownout]}
    components:
      - id: fc
        description: flight-controller processor and scheduler
        faults: [{id: cpu_overload, prior: 2.0e-4, partial: true}]
        anomalies: [{id: scheduler_overrun, causes: [cpu_overload]}]
      - id: imu
        ports: {out: [attitude]}
        faults:
          - {id: gyro_failure, prior: 1.0e-4}
          - {id: accel_bias, prior: 5.0e-4, partial: true}
        anomalies:
          - {id: self_test_failed, causes: [gyro_failure]}
          - {id: attitude_estimate_wrong, causes: [gyro_failure, accel_bias], delay_s: [0, 1]}
        outputs: [{port: attitude, causes: [attitude_estimate_wrong]}]
      - id: compass
        ports: {out: [heading]}
        faults:
          - {id: failed, prior: 1.0e-4}
          - {id: interference, prior: 1.0e-3, partial: true, description: magnetic interference from the power wiring}
        anomalies:
          - {id: no_data, causes: [failed]}
          - {id: heading_wrong, causes: [failed, interference], delay_s: [0, 2]}
        outputs: [{port: heading, causes: [heading_wrong]}]
      - id: baro
        description: barometric altimeter
        ports: {out: [baro_alt]}
        faults: [{id: drift, prior: 1.0e-3, partial: true}]
        anomalies: [{id: alt_wrong, causes: [drift], delay_s: [0, 5]}]
        outputs: [{port: baro_alt, causes: [alt_wrong]}]
      - id: gps
        ports: {out: [gps_alt, gps_pos]}
        faults:
          - {id: alt_error, prior: 1.0e-3, partial: true, description: vertical position bias}
          - {id: loss_of_fix, prior: 5.0e-4}
        anomalies:
          - {id: alt_wrong, causes: [alt_error]}
          - {id: no_fix, causes: [loss_of_fix]}
        outputs:
          - {port: gps_alt, causes: [alt_wrong]}
          - {port: gps_pos, causes: [no_fix]}
      - id: lidar
        description: downward LIDAR, the precision altimeter
        ports: {out: [precise_alt]}
        faults:
          - {id: stuck, prior: 5.0e-4, description: returns a constant range}
          - {id: dropout, prior: 5.0e-4, description: returns no range}
        anomalies:
          - {id: reading_frozen, causes: [stuck]}
          - {id: no_reading, causes: [dropout]}
        outputs: [{port: precise_alt, causes: [reading_frozen]}]
      - id: nav
        description: the navigation filter (EKF) that fuses the sensors
        ports: {in: [precise_alt, baro_alt, gps_alt, gps_pos, attitude, heading]}
        anomalies:
          # Pairwise altimeter disagreement; on the ground all three read about zero.
          - {id: baro_gps_disagree, causes: [in.baro_alt, in.gps_alt], delay_s: [1, 3], modes: [auto, manual, land]}
          - {id: baro_lidar_disagree, causes: [in.baro_alt, in.precise_alt], delay_s: [1, 3], modes: [auto, manual, land]}
          - {id: gps_lidar_disagree, causes: [in.gps_alt, in.precise_alt], delay_s: [1, 3], modes: [auto, manual, land]}
          - {id: attitude_innovation, causes: [in.attitude], delay_s: [0, 1]}
          - {id: yaw_innovation, causes: [in.heading], delay_s: [0, 2]}
          - {id: position_lost, causes: [in.gps_pos]}
        effects:
          - {id: precision_alt_lost, function: precision_altitude, causes: [in.precise_alt]}
          - {id: altitude_degraded, function: altitude_estimation, impact: degraded, causes: [in.baro_alt, in.gps_alt]}
          - {id: heading_degraded, function: heading_estimation, impact: degraded, causes: [in.heading]}
          - {id: position_estimation_lost, function: position_estimation, causes: [in.gps_pos]}
    connections:
      - {from: lidar.precise_alt, to: nav.precise_alt}
      - {from: baro.baro_alt, to: nav.baro_alt}
      - {from: gps.gps_alt, to: nav.gps_alt}
      - {from: gps.gps_pos, to: nav.gps_pos}
      - {from: imu.attitude, to: nav.attitude}
      - {from: compass.heading, to: nav.heading}
