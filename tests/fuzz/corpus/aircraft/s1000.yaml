# DJI S1000+ class octocopter with a 6S2P LiPo pack (docs/formats/aircraft.md).
# Hover: T = 9.5 kg x 9.81 = 93.2 N over 8 x 15 in rotors (A = 0.91 m^2): v_h = 6.46 m/s,
# ideal 602 W, electrical 602 / 0.42 + 70 = 1503 W, about 66 A from the 6S pack.
name: S1000+
mass_kg: 9.5
air_density_kgpm3: 1.225
rotors:
  count: 8
  radius_m: 0.1905        # 15 in propellers
efficiency:
  hover: 0.42             # figure of merit x motor x ESC
  climb: 0.5              # conservative (0.4 - 0.7)
drag_area_m2: 0.08        # C_D x frontal area
avionics_power_w: 70      # flight controller, companion computer, LIDAR, radio
speeds:
  cruise_mps: 5
  max_mps: 12
  max_climb_mps: 2.5
  max_descent_mps: 1.5
  landing_descent_mps: 0.7
battery:
  form: cell_pack
  series: 6
  parallel: 2
  cell_capacity_ah: 10
  cell_resistance_ohm: 0.003
  peukert_exponent: 1.03
  peukert_rated_hours: 1
  max_current_a: 200
  cell_ocv:               # [state of charge, open-circuit volts per cell], LiPo
    - [0.0, 3.27]
    - [0.1, 3.61]
    - [0.2, 3.69]
    - [0.3, 3.73]
    - [0.4, 3.77]
    - [0.5, 3.81]
    - [0.6, 3.86]
    - [0.7, 3.92]
    - [0.8, 3.98]
    - [0.9, 4.07]
    - [1.0, 4.20]
reserves:
  nominal_reserve_soc: 0.25
  pessimistic_reserve_soc: 0.15
  nominal_touchdown_soc: 0.25
  pessimistic_touchdown_soc: 0.18
  nominal_min_cell_v: 3.5
  pessimistic_min_cell_v: 3.3
  hover_allowance_s: 90
uncertainty:
  hover_factor: 1.2
  forward_factor_one: true
  capacity_factor: 0.9
  resistance_factor: 1.5
  worst_wind_mps: 8
  start_soc_sigma: 0.02
