# The S1000+ as a whole: variables, the wiring between the subsystems, the functional
# decomposition, impacts, diagnostic refinements and recoveries. Included by ../model.fml.yaml.
variables:
  alt_agl_m:        {unit: m,   min: 0,  max: 120, description: height above ground level}
  climb_rate_mps:   {unit: m/s, min: -3, max: 5,   description: "vertical speed, up positive"}
  ground_speed_mps: {unit: m/s, min: 0,  max: 15}
  tilt_deg:         {unit: deg, min: 0,  max: 35,  description: largest commanded tilt}

# Top-level wiring (Figure 3): power and signal flow between the subsystems.
connections:
  - {from: power.motor_bus, to: propulsion.bus, delay_s: [0, 0.1]}
  - {from: power.rail_a, to: autopilot.power_a}
  - {from: power.rail_b, to: autopilot.power_b}
  - {from: autopilot.motor_commands, to: propulsion.commands}

# Functional decomposition (Figure 4). `all` is the default AND; the OR nodes are
# power_regulation (either regulator suffices) and propulsion (an octocopter keeps flying, with
# less margin, after losing one arm).
functions:
  - {id: mission, all: [fly, navigation, survey, communication]}
  - {id: fly, all: [attitude_control, propulsion, power_regulation]}
  - {id: attitude_control, implemented_by: [autopilot.imu, autopilot.fc]}
  - {id: propulsion, any: [thrust_arm1, thrust_arm2, thrust_arm3, thrust_arm4,
                           thrust_arm5, thrust_arm6, thrust_arm7, thrust_arm8]}
  - {id: thrust_arm1, implemented_by: [propulsion.esc1, propulsion.motor1]}
  - {id: thrust_arm2, implemented_by: [propulsion.esc2, propulsion.motor2]}
  - {id: thrust_arm3, implemented_by: [propulsion.esc3, propulsion.motor3]}
  - {id: thrust_arm4, implemented_by: [propulsion.esc4, propulsion.motor4]}
  - {id: thrust_arm5, implemented_by: [propulsion.esc5, propulsion.motor5]}
  - {id: thrust_arm6, implemented_by: [propulsion.esc6, propulsion.motor6]}
  - {id: thrust_arm7, implemented_by: [propulsion.esc7, propulsion.motor7]}
  - {id: thrust_arm8, implemented_by: [propulsion.esc8, propulsion.motor8]}
  - {id: power_regulation, any: [regulation_a, regulation_b]}
  - {id: regulation_a, implemented_by: [power.regulator_a]}
  - {id: regulation_b, implemented_by: [power.regulator_b]}
  - {id: navigation, all: [position_estimation, heading_estimation, altitude_estimation]}
  - {id: position_estimation, implemented_by: [autopilot.gps]}
  - {id: heading_estimation, implemented_by: [autopilot.compass]}
  - {id: altitude_estimation, implemented_by: [autopilot.baro, autopilot.nav]}
  - {id: survey, all: [imaging, precision_altitude]}
  - {id: imaging, implemented_by: [payload.camera, payload.gimbal]}
  - {id: precision_altitude, implemented_by: [autopilot.lidar]}
  - {id: communication, implemented_by: [telemetry.radio]}
  # A separate root: the energy source, which the backup-battery recovery restores.
  - {id: power_supply, implemented_by: [power.main_battery]}

# Fault impact model (Figure 5A): ambiguity groups → functions and operational restrictions.
impacts:
  - faults: [autopilot.lidar.stuck]
    functions: {lost: [precision_altitude]}
    restrict: {alt_agl_m: {min: 9.144}}           # 30 ft above ground without the LIDAR
    description: baro and GPS altitude have larger error margins than the LIDAR
  - faults: [autopilot.lidar.dropout]
    functions: {lost: [precision_altitude]}
    restrict: {alt_agl_m: {min: 9.144}}
  - faults: [autopilot.baro.drift]
    functions: {degraded: [navigation, altitude_estimation]}
    restrict: {alt_agl_m: {min: 5, max: 100}, climb_rate_mps: {min: -2, max: 3}}
  - faults: [autopilot.gps.alt_error]
    functions: {degraded: [navigation]}
    restrict: {alt_agl_m: {max: 100}}
  # The altitude ambiguity group before active diagnosis: the conservative union.
  - faults: [autopilot.lidar.stuck, autopilot.baro.drift, autopilot.gps.alt_error]
    functions: {lost: [precision_altitude], degraded: [navigation]}
    restrict: {alt_agl_m: {min: 9.144, max: 100}, climb_rate_mps: {min: -2, max: 3}}
  - faults: [autopilot.gps.loss_of_fix]
    functions: {lost: [position_estimation]}
    force_mode: land
  - faults: [autopilot.compass.interference]
    functions: {degraded: [heading_estimation]}
    restrict: {ground_speed_mps: {max: 8}}
  - faults: [autopilot.imu.gyro_failure]
    functions: {lost: [attitude_control]}
    force_mode: land
  - faults: [power.main_battery.weak]
    functions: {degraded: [power_supply]}
    restrict: {climb_rate_mps: {max: 2.0}}
  - faults: [power.main_battery.overheat]
    functions: {degraded: [power_supply]}
    restrict: {climb_rate_mps: {max: 1.0}}
    force_mode: land
  - faults: [power.regulator_a.failed]
    functions: {degraded: [power_regulation]}
  - faults: [power.regulator_b.failed]
    functions: {degraded: [power_regulation]}
  # Losing one ESC + motor pair: propulsion degraded, gentle climbs and tilts only.
  - {faults: [propulsion.motor1.failed], functions: {degraded: [propulsion]}, restrict: &one_arm_out {climb_rate_mps: {max: 1.5}, tilt_deg: {max: 20}, ground_speed_mps: {max: 8}}}
  - {faults: [propulsion.motor2.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor3.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor4.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor5.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor6.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor7.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.motor8.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc1.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc2.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc3.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc4.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc5.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc6.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc7.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - {faults: [propulsion.esc8.failed], functions: {degraded: [propulsion]}, restrict: *one_arm_out}
  - faults: [telemetry.radio.link_loss]
    functions: {lost: [communication]}
  - faults: [payload.camera.failed]
    functions: {lost: [imaging]}

# Diagnostic refinement model (Figure 5B): the altitude ambiguity group and the Altitude Check.
refinements:
  - group: [autopilot.lidar.stuck, autopilot.baro.drift, autopilot.gps.alt_error]
    description: inconsistent altitude readings; the climb shows which altimeter does not follow
    procedures:
      - id: altitude_check
        description: climb 4 m, hold, come back; every altimeter must follow the climb
        maneuver: {climb_m: 4, hold_s: 2}
        duration_s: 10
        enables: [tests.ad_lidar_tracks_climb, tests.ad_baro_tracks_climb, tests.ad_gps_tracks_climb]
        requires:
          mode: [auto]
          alt_agl_m: {min: 2}
          ground_speed_mps: {max: 1}
          at_waypoint_tag: ad_allowed                 # e.g. not under a bridge
        cost: 1

# Recovery models (Section 4.5): reconfigurations of subsystems.
recoveries:
  - id: backup_battery
    description: switch the bus to the smaller backup battery; avoid strong climbs afterwards
    trigger: [power.main_battery.weak]
    requires: {mode: [auto, manual, land]}
    result_mode: auto
    restores: [power_supply]
    restrict: {climb_rate_mps: {max: 1.0}}
    once: true
  - id: gps_course_heading
    description: take the heading from the GPS course over ground instead of the compass
    trigger: [autopilot.compass.interference]
    requires: {mode: [auto], ground_speed_mps: {min: 3}}
    restores: [heading_estimation]
    restrict: {ground_speed_mps: {min: 3}}
