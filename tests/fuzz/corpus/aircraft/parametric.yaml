name: small
mass_kg: 1.5
rotors: {count: 4, radius_m: 0.127}
efficiency: {hover: 0.5, climb: 0.5}
speeds: {cruise_mps: 5, max_mps: 10, max_climb_mps: 2, max_descent_mps: 1}
battery: {form: parametric, series: 3, energy_j: 202426.858, v_l_v: 11.148, lambda: 0.046,
          gamma: 3.355, mu_v: 2.759, beta: 8.482, resistance_ohm: 0.027, max_current_a: 40}
reserves: {nominal_reserve_soc: 0.3}
uncertainty: {hover_factor: 1.1, worst_wind_mps: 5}
