#pragma once
// A schema of Table 1 as a unit (paper, Algorithm 1; decision.md "Schemas"): it looks at a
// search node and offers candidate actions, each either not applicable (with the reason) or
// with its outcome — the actions to fly, the rest of the mission G1, the health F' and whether
// it ends the plan. The search (search.hpp) runs the shared `predict_forward` and `is_safe` on
// every outcome, so a new schema needs no change to the search: register it in a SchemaSet.
// Repetition rules (a recovery once, a procedure at most N times, not twice in one place) live
// with their schema.
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "haven/fml/compiled_model.hpp"
#include "haven/planning/capabilities.hpp"
#include "haven/planning/environment.hpp"
#include "haven/planning/plan.hpp"
#include "haven/planning/types.hpp"

namespace haven::planning {

// Everything constant over one decision.
struct Context {
  const fml::CompiledModel& model;
  const Mission& mission;
  const Airspace& airspace;
  const EnergyModel& energy;
  const AircraftLimits& limits;
  const Options& options;
};

// A search node: the predicted state after the plan so far (the active path only).
struct Node {
  State state;
  Battery battery;
  Health health;
  Capabilities caps;
  std::size_t next = 0;  // index of w_i in the mission (G = mission[next..])
  int depth = 0;
  int severity = 0;
  int goals_lost = 0;
  bool root = false;                        // LI and P act only here
  std::vector<std::string> exempt_volumes;  // a start inside a foreign volume: leave it first
  bool below_floor = false;                 // a start below the minimum height: climb out first
  // AD places already used on this path ("not in the same place twice").
  std::vector<std::string> ad_places;

  // Where predict_forward starts the node after an action: every field but `health` (set when
  // the plan goes on) and `caps` (computed by the search for a node it expands). A field added
  // above is added here.
  Node successor_base() const {
    Node x;
    x.state = state;
    x.battery = battery;
    x.next = next;
    x.depth = depth;
    x.severity = severity;
    x.goals_lost = goals_lost;
    x.root = root;
    x.exempt_volumes = exempt_volumes;
    x.below_floor = below_floor;
    x.ad_places = ad_places;
    return x;
  }
};

enum class ActionKind { go_to, climb_to, maneuver, reconfigure, land, deploy };

struct Action {
  ActionKind kind = ActionKind::go_to;
  std::string label;
  Position target;       // go_to / climb_to / land
  double speed_mps = 0;  // 0 = the aircraft's cruise speed
  bool survey = false;
  double climb_m = 0;     // maneuver
  double hold_s = 0;      // maneuver
  double duration_s = 0;  // maneuver
};

struct Outcome {
  std::vector<Action> actions;
  std::size_t next = 0;              // G1
  std::optional<Health> health;      // F' (when the schema changes it)
  std::optional<Terminal> terminal;  // ends the plan
  bool emergency = false;            // may leave the own volume (DA, LI)
  int severity = 0;
  int goals_lost = 0;
  std::vector<std::string> add_recoveries;
  std::optional<std::string> mode;       // new mode id
  std::optional<std::string> procedure;  // counted in procedures_flown
  std::optional<std::string> ad_place;
  std::optional<std::vector<std::string>> tags_here;  // tags of the spot reached
  std::string site;
  std::string route;
};

// What every candidate of a schema leads to at best, known before it expands: the class of plan
// each one ends (decision.md's plan order) and the severity it adds. Best mode uses it to skip
// a schema whose every candidate ends a plan that cannot beat the best one so far.
struct Prospect {
  Terminal terminal = Terminal::parachute;
  int severity = 0;
};

// Its arguments and reason are for the trace: without one (Options::trace_cap 0) the schemas
// leave them empty — a candidate that does not apply still has `not_applicable` set.
struct Candidate {
  std::map<std::string, std::string> args;
  std::optional<Rejection> not_applicable;  // set: the schema does not apply, and why
  Outcome outcome;
};

class Schema {
 public:
  virtual ~Schema() = default;
  virtual std::string_view name() const = 0;  // "FP", "DA", …
  virtual bool root_only() const { return false; }
  // Whether its candidates fly on (FP, AD, S, DA). A mode forced by a fault's impact
  // (Capabilities::forced_mode) ends planned flight, so the search does not expand such a
  // schema there; the default is the safe one for a new schema.
  virtual bool plans_flight() const { return true; }
  // Set by a schema whose every candidate ends the plan (DA, LI, P): see Prospect. nullopt (the
  // default) when its candidates may go on or their class is not known beforehand.
  virtual std::optional<Prospect> prospect() const { return std::nullopt; }
  // Offer candidates in the schema's own order; `emit` returns true to stop early.
  virtual void expand(const Context& ctx, const Node& node,
                      const std::function<bool(Candidate&&)>& emit) const = 0;
};

// The ordered schemas the search tries.
class SchemaSet {
 public:
  void add(std::unique_ptr<Schema> schema) { schemas_.push_back(std::move(schema)); }
  // Inserts before the schema named `before` (or at the end when absent).
  void insert_before(std::string_view before, std::unique_ptr<Schema> schema);
  const std::vector<std::unique_ptr<Schema>>& schemas() const { return schemas_; }

 private:
  std::vector<std::unique_ptr<Schema>> schemas_;
};

// Table 1 in its order: done, FP, AD, R, S, DA, LI, P.
SchemaSet table1_schemas();

// The individual schemas, for tests and for building custom sets.
std::unique_ptr<Schema> make_done_schema();
std::unique_ptr<Schema> make_follow_plan_schema();
std::unique_ptr<Schema> make_active_diagnosis_schema();
std::unique_ptr<Schema> make_reconfigure_schema();
std::unique_ptr<Schema> make_shortcut_schema();
std::unique_ptr<Schema> make_divert_schema();
std::unique_ptr<Schema> make_land_now_schema();
std::unique_ptr<Schema> make_parachute_schema();

// What a survey leg needs: the first profile function missing from `caps`, if any.
std::optional<std::string> missing_survey_function(const Context& ctx, const Capabilities& caps);

}  // namespace haven::planning
