fml: 1
system: s1000
modes: [ground, auto, manual, land]
variables:
  alt_agl_m:        {unit: m,   min: 0,  max: 120}
  climb_rate_mps:   {unit: m/s, min: -3, max: 5}
  ground_speed_mps: {unit: m/s, min: 0,  max: 15}
components:
  - id: autopilot
    components:
      - id: lidar
        ports: {out: [precise_alt]}
        faults:    [{id: stuck, prior: 1.0e-4}, {id: dropout}]
        anomalies: [{id: reading_wrong, causes: [stuck, dropout]}]
        outputs:   [{port: precise_alt, causes: [reading_wrong]}]
      - id: nav
        ports: {in: [precise_alt, baro_alt, gps_alt]}
        anomalies:
          - id: alt_disagree
            causes: [in.precise_alt, in.baro_alt, in.gps_alt]
            delay_s: [0, 2]
        effects:   [{id: precision_alt_lost, function: precision_altitude, causes: [in.precise_alt]}]
    connections:
      - {from: lidar.precise_alt, to: nav.precise_alt}
  - id: tests
    tests:
      - {id: alt_consistency, causes: [autopilot.nav.alt_disagree], modes: [auto, manual]}
      - {id: ad_lidar_tracks_climb, causes: [autopilot.lidar.reading_wrong], active: true}
functions:
  - {id: fly_survey, all: [navigation, precision_altitude, propulsion, power_regulation]}
  - {id: power_regulation, any: [regulation_a, regulation_b]}
  - {id: precision_altitude, implemented_by: [autopilot.lidar]}
  - {id: navigation}
  - {id: propulsion}
  - {id: regulation_a}
  - {id: regulation_b}
impacts:
  - faults: [autopilot.lidar.stuck]
    functions: {lost: [precision_altitude]}
    restrict: {alt_agl_m: {min: 9.144}}
refinements:
  - group: [autopilot.lidar.stuck, autopilot.lidar.dropout]
    procedures:
      - id: altitude_check
        maneuver: {climb_m: 4}
        duration_s: 8
        enables: [tests.ad_lidar_tracks_climb]
        requires:
          mode: [auto]
          alt_agl_m: {min: 2}
          ground_speed_mps: {max: 1}
          at_waypoint_tag: ad_allowed
        cost: 1
