#pragma once
// The Decision Maker's inputs as plain values (decision.md, "Inputs"). Positions are in the
// world's local frame: east/north metres from the world origin, altitude metres AMSL. The
// adapters (world_adapter.hpp) convert from WGS84 with the world's geodesy; nothing here knows
// about latitude and longitude.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace haven::planning {

struct Position {
  double east_m = 0;
  double north_m = 0;
  double alt_amsl_m = 0;
  friend bool operator==(const Position&, const Position&) = default;
};
// All three coordinates are numbers.
inline bool finite(const Position& p) {
  return std::isfinite(p.east_m) && std::isfinite(p.north_m) && std::isfinite(p.alt_amsl_m);
}

struct Waypoint {
  std::string id;
  Position position;
  double speed_mps = 0;           // 0 = the aircraft's cruise speed
  bool survey = false;            // the leg to it needs the mission profile's functions
  bool no_skip = false;           // the shortcut schema may not drop it
  bool ad_allowed = false;        // active-diagnosis maneuvers may be flown here
  std::vector<std::string> tags;  // every tag as given (survey, no_skip, ad_allowed, others)
  double value = 1;               // what is lost when the goal is sacrificed
};

struct Mission {
  std::string id;
  std::vector<Waypoint> waypoints;            // the remaining waypoints, in order
  std::vector<std::string> survey_functions;  // function ids a survey leg needs
  bool allow_shortcuts = true;                // the profile allows the S schema
};

// The aircraft's state X.
struct State {
  Position position;
  double ground_speed_mps = 0;
  double t_s = 0;                      // mission time; volume windows use the same clock
  double soc_fraction = 1;             // state of charge of the active battery, 0..1
  double soc_sigma = 0;                // 1σ of that estimate; the pessimistic corner starts at −2σ
  std::string mode;                    // a mode id of the model ("auto"); empty = initial mode
  std::vector<std::string> tags_here;  // waypoint tags of the current spot (e.g. ad_allowed)
  std::vector<std::string> recoveries_used;
  std::map<std::string, std::uint32_t> procedures_flown;  // procedure id → times flown
};

enum class FaultLabel { good, bad, suspect, unknown };

struct AmbiguityGroup {
  std::vector<std::size_t> faults;             // indices into the model's faults
  std::vector<std::string> ranked_procedures;  // best first (diagnosis's ranking); may be empty
};

// Planning's health input F: one label per fault of the model, the ambiguity groups.
struct Health {
  std::vector<FaultLabel> labels;  // per fault index; missing entries count as good
  std::vector<AmbiguityGroup> groups;
};

// The aircraft's own limits (before fault restrictions).
struct AircraftLimits {
  double cruise_speed_mps = 5;
  double max_speed_mps = 15;
  double max_climb_mps = 3;
  double max_descent_mps = 2;
  double min_agl_m = 0;               // mission floor (0 = none beyond terrain clearance)
  double max_agl_m = 120;             // regulatory ceiling
  double soc_reserve = 0.15;          // everywhere along the plan (pessimistic corner)
  double soc_landing_reserve = 0.20;  // on touchdown (pessimistic corner)
  double landing_hover_s = 60;        // missed-approach allowance at the destination
  double transit_agl_m = 15;          // default height of emergency routes
};

}  // namespace haven::planning
