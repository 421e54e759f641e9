# The Test block (Figure 3): a logical block that groups every alarm of the system.
# Active-diagnosis ("AD") tests are observable only while a procedure that enables them runs.
components:
  - id: tests
    description: monitored alarms; the monitor spec binds each to a formula
    tests:
      # One altitude-consistency alarm: any pair of the three altimeters disagrees.
      - id: alt_consistency
        causes: [autopilot.nav.baro_gps_disagree, autopilot.nav.baro_lidar_disagree, autopilot.nav.gps_lidar_disagree]
        modes: [auto, manual, land]
        latching: true
      # Altitude Check (Figure 5B): each altimeter must follow the commanded climb.
      - {id: ad_lidar_tracks_climb, active: true, causes: [autopilot.lidar.reading_frozen]}
      - {id: ad_baro_tracks_climb, active: true, causes: [autopilot.baro.alt_wrong]}
      - {id: ad_gps_tracks_climb, active: true, causes: [autopilot.gps.alt_wrong]}
      - {id: lidar_no_data, causes: [autopilot.lidar.no_reading], delay_s: [0, 1]}
      - {id: gps_fix_lost, causes: [autopilot.nav.position_lost], delay_s: [0, 2]}
      - {id: ekf_attitude_innovation, causes: [autopilot.nav.attitude_innovation]}
      - {id: imu_self_test, causes: [autopilot.imu.self_test_failed]}
      - {id: ekf_yaw_innovation, causes: [autopilot.nav.yaw_innovation]}
      - {id: compass_health, causes: [autopilot.compass.no_data]}
      - {id: fc_overrun, causes: [autopilot.fc.scheduler_overrun]}
      - {id: battery_voltage_low, causes: [power.main_battery.voltage_sag]}
      - {id: battery_capacity_low, causes: [power.main_battery.capacity_fade]}
      - {id: battery_temperature_high, causes: [power.main_battery.high_temperature], latching: true}
      - {id: backup_battery_low, causes: [power.backup_battery.low_charge]}
      - {id: regulator_a_voltage, causes: [power.regulator_a.no_output]}
      - {id: regulator_b_voltage, causes: [power.regulator_b.no_output]}
      - {id: telemetry_timeout, causes: [telemetry.radio.no_link]}
      - {id: rssi_low, causes: [telemetry.radio.weak_signal], delay_s: [0, 5]}
      - {id: camera_heartbeat_lost, causes: [payload.camera.no_heartbeat]}
      - {id: gimbal_error, causes: [payload.gimbal.pointing_error]}
      # Propulsion: ESC telemetry flags work on the ground; RPM and attitude tracking only with
      # the motors armed.
      - id: attitude_tracking_error
        causes: [propulsion.motor1.no_thrust, propulsion.motor2.no_thrust, propulsion.motor3.no_thrust, propulsion.motor4.no_thrust, propulsion.motor5.no_thrust, propulsion.motor6.no_thrust, propulsion.motor7.no_thrust, propulsion.motor8.no_thrust]
        delay_s: [0.2, 1]
        modes: [auto, manual, land]
      - {id: esc1_fault_flag, causes: [propulsion.esc1.no_drive]}
      - {id: esc2_fault_flag, causes: [propulsion.esc2.no_drive]}
      - {id: esc3_fault_flag, causes: [propulsion.esc3.no_drive]}
      - {id: esc4_fault_flag, causes: [propulsion.esc4.no_drive]}
      - {id: esc5_fault_flag, causes: [propulsion.esc5.no_drive]}
      - {id: esc6_fault_flag, causes: [propulsion.esc6.no_drive]}
      - {id: esc7_fault_flag, causes: [propulsion.esc7.no_drive]}
      - {id: esc8_fault_flag, causes: [propulsion.esc8.no_drive]}
      - {id: motor1_rpm_low, causes: [propulsion.motor1.no_thrust], modes: [auto, manual, land]}
      - {id: motor2_rpm_low, causes: [propulsion.motor2.no_thrust], modes: [auto, manual, land]}
      - {id: motor3_rpm_low, causes: [propulsion.motor3.no_thrust], modes: [auto, manual, land]}
      - {id: motor4_rpm_low, causes: [propulsion.motor4.no_thrust], modes: [auto, manual, land]}
      - {id: motor5_rpm_low, causes: [propulsion.motor5.no_thrust], modes: [auto, manual, land]}
      - {id: motor6_rpm_low, causes: [propulsion.motor6.no_thrust], modes: [auto, manual, land]}
      - {id: motor7_rpm_low, causes: [propulsion.motor7.no_thrust], modes: [auto, manual, land]}
      - {id: motor8_rpm_low, causes: [propulsion.motor8.no_thrust], modes: [auto, manual, land]}
