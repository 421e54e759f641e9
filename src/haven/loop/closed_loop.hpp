#pragma once
// The closed loop of the paper's Figure 2 in simulation: the sim's vehicle, sensors and injected
// faults as the truth; the on-board apps (monitor, diagnosis, decision, executive) wired on the
// runtime's bus at their rates; ground messages delivered at their times. The sim never sees the
// on-board side and the on-board side only sees sensor frames, so the outcome comes out of the
// parts. This module is the one place where truth and on-board meet (it sits below both `sim`
// and `runtime`); `haven simulate` and `haven campaign` are thin shells around it.
//
// Contract: `fly` reads the scenario's files (model, monitors, world, aircraft, ground-message
// sources) and never throws; the same scenario and seed give the same result, field for field,
// except `decision_wall_s`, which is measured only when a clock is given.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/planning/plan.hpp"
#include "haven/sim/scenario.hpp"
#include "haven/world/world.hpp"

namespace haven::loop {

enum class Outcome { mission_complete, diverted, landed_now, landed, parachute, unsafe, timeout };
std::string_view to_string(Outcome outcome);

struct TimelineEvent {
  double t_s = 0;
  std::string kind;  // fault_injected, test_failed, ambiguity, diagnosed, decision, plan_adopted, …
  std::string text;
};

// The truth, once a second: where the vehicle was, how high above the ground, the charge.
struct TrackSample {
  double t_s = 0;
  planning::Position position;  // world frame, altitude AMSL
  double alt_agl_m = 0;
  double soc_fraction = 0;
};

// A decision that changed the plan (offered to the executive), with its whole search trace.
struct DecisionRecord {
  double t_s = 0;
  planning::Decision decision;
};

// A plan the executive adopted, re-checked by the independent validator against the world of
// that moment: `violations` must stay empty in every run.
struct AdoptedPlan {
  double t_s = 0;
  std::string summary;  // "divert [AD DA] to EAST"
  std::vector<planning::Rejection> violations;
};

struct RunOptions {
  bool keep_log = false;                 // every bus message as one JSON line
  std::function<double()> wall_clock_s;  // measures each decision when given (campaign latency)
};

struct RunResult {
  Outcome outcome = Outcome::timeout;
  std::string site;  // where it landed, for a divert
  double end_t_s = 0;
  double final_soc = 0;
  planning::Position final_position;
  std::size_t decisions = 0;
  std::vector<TimelineEvent> events;
  std::vector<TrackSample> track;
  std::vector<DecisionRecord> offered;  // decisions that changed the plan, in order
  std::vector<AdoptedPlan> adopted;
  std::size_t validator_violations = 0;  // summed over `adopted`
  std::vector<double> decision_wall_s;   // per decision, when RunOptions::wall_clock_s is set
  std::vector<std::string> log_lines;
  // What the report needs to draw the run.
  std::shared_ptr<const fml::CompiledModel> model;
  std::shared_ptr<const world::World> world;  // as at the start
  std::string mode = "auto";
};

core::Result<RunResult> fly(const sim::Scenario& scenario, const RunOptions& options = {});

}  // namespace haven::loop
