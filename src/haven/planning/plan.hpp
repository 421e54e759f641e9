#pragma once
// The DM's outputs (decision.md, "Outputs"): a plan, the search trace, and how the search ended.
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "haven/planning/environment.hpp"
#include "haven/planning/types.hpp"

namespace haven::planning {

enum class Terminal { mission_complete, divert, land_now, parachute };
enum class StepKind { go_to, maneuver, reconfigure, land, deploy };

std::string_view to_string(Terminal terminal);
std::string_view to_string(StepKind kind);

// One step of a plan with its predicted end state.
struct Step {
  StepKind kind = StepKind::go_to;
  std::string schema;    // the schema that produced it ("FP", "AD", "DA", …)
  std::string label;     // waypoint, procedure, recovery, site or route id
  Position position;     // where the step ends
  double speed_mps = 0;  // commanded speed for go_to
  double t_s = 0;        // predicted time at the end of the step
  double alt_agl_m = 0;
  double soc_fraction = 0;      // nominal
  double soc_pessimistic = 0;   // pessimistic corner
  bool emergency = false;       // may leave the own operating volume (DA, LI)
  bool survey = false;          // a survey leg (needs the profile's functions)
  double maneuver_climb_m = 0;  // maneuver: climbs this much above `position` and comes back
};

struct Plan {
  Terminal terminal = Terminal::parachute;
  int severity = 0;    // summed over the schemas used
  int goals_lost = 0;  // waypoints given up by shortcuts
  int diagnoses = 0;   // AD steps (each resolves an ambiguity group)
  std::vector<Step> steps;
  std::vector<std::string> schemas;  // in order
  std::string site;                  // landing site id (divert)
  std::string route;                 // route id (divert)
  double energy_margin = 0;          // pessimistic SoC at the end minus the landing reserve
  double duration_s = 0;
  bool validated = false;
  Position start;
  double start_t_s = 0;
  double start_soc = 0;
  double start_soc_pessimistic = 0;  // after the −2σ of the estimate
  double start_ground_speed_mps = 0;
};

// Plan order of decision.md: mission concluded (fewer goals lost first) < divert < land now <
// parachute, then lower summed severity, larger energy margin, shorter time. true if a < b.
// One key the spec leaves open is added after the terminal class: among plans of the same
// class, the one that flies more active diagnosis is preferred. Plans are made for the worst
// outcome of a procedure, so without that key `best` would never diagnose (a divert now always
// costs less than diagnose-then-divert), against decision.md's rule that an ambiguity whose
// members' impacts differ is resolved.
bool better(const Plan& a, const Plan& b);

enum class Verdict { accepted, rejected, not_applicable, pruned, chosen };
std::string_view to_string(Verdict verdict);

// A rejection names the check, the place and the time.
struct Rejection {
  std::string check;  // "min_agl", "reserved_volume", "fence", "energy", …
  std::string detail;
  Position where;
  double t_s = 0;
};

struct TraceNode {
  std::size_t id = 0;
  std::size_t parent = 0;  // id of the parent node; the root has parent == id == 0
  int depth = 0;
  std::string schema;
  std::map<std::string, std::string> args;  // waypoint, site, route, procedure, recovery
  Verdict verdict = Verdict::rejected;
  std::optional<Rejection> rejection;  // for rejected / not_applicable
  std::vector<Position> route;         // the polyline flown (DA routes, for GeoJSON)
};

enum class SearchStatus { found, best_so_far, timeout, infeasible };
std::string_view to_string(SearchStatus status);

struct Trace {
  std::vector<TraceNode> nodes;  // in the order explored; node 0 is the root
  std::size_t expanded = 0;      // schema candidates evaluated
  std::size_t max_depth = 0;
  bool truncated = false;  // more nodes than the trace cap
};

enum class SearchMode { first, best };

// How long the search may run. The planner reads no clock: `now_s` is the caller's (house
// rule 1); without it only the node budget bounds the search.
struct Budget {
  std::function<double()> now_s;   // may be empty
  double deadline_s = 0;           // compared with now_s(); ignored without now_s
  std::size_t max_nodes = 200000;  // schema candidates evaluated
};

// An independent check of a finished plan (the validation module), injected so planning does
// not depend on it. Returns the violations; empty = safe.
using PlanChecker = std::function<std::vector<Rejection>(const Plan&)>;

struct Options {
  SearchMode mode = SearchMode::first;
  Budget budget;
  std::size_t max_depth = 0;      // 0 = number of waypoints + 8
  std::size_t trace_cap = 20000;  // nodes kept in the trace (the search itself keeps
                                  // only the active path)
  std::size_t max_routes_per_site = 4;
  double cruise_agl_m = 0;  // emergency routes; 0 = aircraft transit_agl_m
  PlanChecker checker;      // run on every plan before it is emitted
};

struct Decision {
  Plan plan;
  SearchStatus status = SearchStatus::infeasible;
  Trace trace;
  std::size_t validator_rejections = 0;
};

}  // namespace haven::planning
