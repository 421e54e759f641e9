#pragma once
// The independent plan checker (decision.md "Validator"; ARCHITECTURE "Checked"). It re-flies a
// plan's steps at a finer step with its own code — point samples against the world's point
// queries and footprints, its own capability reading of the model, and the prognostics battery
// model run over segments rebuilt from the plan's times and positions — and never calls the
// planner's prediction or check code. It reads the plan's types only.
//
// Rules (each violation names the rule, the place and the time):
//   terrain      every sample above the terrain (the final descent of a landing excepted)
//   min_agl      at or above the floor (the aircraft's and the impacts' alt_agl_m minimum),
//                except while it has not moved more than 1 m horizontally from the start (a
//                climb out, a maneuver there) and during a landing's descent
//   max_agl      at or below the ceiling
//   obstacle     never inside an obstacle below its top
//   reserved_volume  never inside a volume reserved for others or a no-fly zone while active —
//                except one the plan starts inside, until the first leg has left it
//   own_volume   inside an own operating volume except on emergency steps (DA, LI, P)
//   fence        never inside an exclusion fence / outside an inclusion fence, unless the fence's
//                required function is available
//   speed, climb  the rebuilt speeds within the aircraft's and the restrictions' limits
//   soc_reserve, landing_reserve, battery  the prognostics run (nominal and pessimistic corner)
//   landing_site a divert ends at its site and the site is not in a no-fly zone
//   timeline     times increase, positions finite
// A parachute plan is always valid (the fallback that is always there).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "haven/fml/compiled_model.hpp"
#include "haven/planning/plan.hpp"
#include "haven/planning/types.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/world/world.hpp"

namespace haven::validation {

struct Violation {
  std::string rule;
  std::string detail;
  planning::Position where;
  double t_s = 0;
  std::size_t step = 0;  // index of the step whose leg it is in
};

struct ValidateOptions {
  double step_m = 2.0;   // spatial sampling (the planner's queries are exact per segment)
  double step_s = 0.5;   // and temporal
  double min_agl_m = 0;  // the aircraft's own floor
  double max_agl_m = 120;
  double soc_reserve = 0.15;  // used when no aircraft is given
  double soc_landing_reserve = 0.20;
  double max_speed_mps = 15;
  double max_climb_mps = 3;
  double max_descent_mps = 2;
  double tolerance_m = 0.05;
  std::size_t max_samples = 200000;  // a hostile plan cannot make the check unbounded
};

struct Report {
  std::vector<Violation> violations;
  std::size_t samples = 0;
  bool ok() const { return violations.empty(); }
};

// `model` and `health` give the restrictions and functions (optional: without them only the
// aircraft's limits apply and every conditional fence is closed); `aircraft` the battery model
// (optional: without it the plan's own SoC figures are checked against the reserves).
Report validate(const planning::Plan& plan, const world::World& world,
                const prognostics::Aircraft* aircraft, const fml::CompiledModel* model,
                const planning::Health* health, const planning::State* start,
                ValidateOptions options = {});

// The options from an aircraft profile.
ValidateOptions options_for(const prognostics::Aircraft& aircraft);

// A PlanChecker for the planner that runs `validate` (the references must outlive it). The
// aircraft's battery model is built once for every plan the checker sees: `battery`, when the
// caller keeps it across decisions (it must be `aircraft->predictor()`), else built here.
planning::PlanChecker make_checker(const world::World& world, const prognostics::Aircraft* aircraft,
                                   const fml::CompiledModel* model, const planning::Health* health,
                                   const planning::State* start, ValidateOptions options = {},
                                   std::shared_ptr<const prognostics::Predictor> battery = nullptr);

namespace detail {
// True when segment ab surely touches no edge of the polygon's rings (every edge strictly on one
// side of the segment's line or the segment strictly on one side of the edge's, beyond rounding).
// With both ends covered by the polygon, the segment is then covered by it (exposed for tests).
bool clear_of_edges(const world::Point2& a, const world::Point2& b, const world::Polygon2& polygon);
}  // namespace detail

}  // namespace haven::validation
