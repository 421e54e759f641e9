#pragma once
// The aircraft profile: what prognostics (and the planner's limit checks) need to know about one
// airframe — mass, rotors, efficiencies, speeds, climb and descent limits, the battery and the
// reserves. File format: docs/formats/aircraft.md (YAML). The reader reports every problem with
// file, line and column and never throws across its boundary.
#include <string>
#include <string_view>

#include "haven/core/error.hpp"
#include "haven/prognostics/energy.hpp"

namespace haven::prognostics {

struct SpeedLimits {
  double cruise_speed_mps = 0.0;     // default horizontal ground speed of a goto
  double max_speed_mps = 0.0;        // maximum horizontal airspeed
  double max_climb_mps = 0.0;        // maximum vertical speed up (> 0)
  double max_descent_mps = 0.0;      // maximum vertical speed down (> 0, a magnitude)
  double landing_descent_mps = 0.0;  // vertical speed of the final descent (> 0)
};

// Reserves and thresholds (prognostics.md "Uncertainty and reserves"). Voltages per cell.
struct Reserves {
  double nominal_reserve_soc = 0.25;      // in-flight, nominal run
  double pessimistic_reserve_soc = 0.15;  // in-flight, pessimistic corner
  double nominal_touchdown_soc = 0.25;
  double pessimistic_touchdown_soc = 0.18;
  double nominal_min_cell_v = 3.5;
  double pessimistic_min_cell_v = 3.3;
  double hover_allowance_s = 90.0;  // missed-approach hover at the destination
};

struct Aircraft {
  std::string name;
  RotorcraftParams rotorcraft{};
  SpeedLimits speeds{};
  BatteryParams battery{};
  int cell_count_series = 0;   // cells in series (for per-cell voltages)
  double max_current_a = 0.0;  // pack limit
  Reserves reserves{};
  Uncertainty uncertainty{};  // the pessimistic box

  Predictor predictor() const;
  Limits nominal_limits() const;
  Limits pessimistic_limits() const;
};

// Parses an aircraft profile; `file` names the source in diagnostics.
core::Result<Aircraft> parse_aircraft(std::string_view text, std::string_view file);
// Reads and parses a file (unreadable → ErrorKind::unreadable).
core::Result<Aircraft> load_aircraft(const std::string& path);

}  // namespace haven::prognostics
