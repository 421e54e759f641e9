#pragma once
// The executive (the paper's PLEXIL role): flies the adopted plan step by step and says where it
// is, at 10 Hz. It turns plan steps into vehicle commands:
//   go_to       fly to the step's position at its speed (arrival: within the tolerances below)
//   maneuver    the active-diagnosis procedure of the model: climb by `climb_m`, hold `hold_s`,
//               come back down to where it started; the procedure is "running" meanwhile, so
//               the monitors evaluate its active tests
//   reconfigure one tick: the recovery is applied (its id is reported)
//   land        descend vertically at the step's position until the vehicle reports landed
//   deploy      the parachute
// Plan switching: a new plan is adopted only if it is validated, and only at a safe point —
// never in the middle of a maneuver, a landing or after the parachute; otherwise it waits and
// the newest offered plan is taken at the next safe point.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "haven/fml/compiled_model.hpp"
#include "haven/planning/plan.hpp"

namespace haven::runtime {

// What the executive knows of the vehicle (the navigation estimate, not the truth).
struct VehicleEstimate {
  planning::Position position;
  double ground_speed_mps = 0;
  bool landed = false;
};

enum class CommandKind { hold, go_to, land, deploy_parachute };

struct VehicleCommand {
  CommandKind kind = CommandKind::hold;
  planning::Position target;  // go_to: where; hold: where to stay; land: above which to descend
  double speed_mps = 0;       // horizontal, go_to
  double climb_mps = 0;       // vertical rate limit for the altitude change, go_to
};

enum class ExecutiveEventKind {
  plan_adopted,
  plan_rejected,  // offered but not validated
  step_started,
  step_completed,
  procedure_started,  // an active-diagnosis maneuver
  procedure_ended,
  recovery_applied,
  landed,
  parachute_deployed,
  plan_finished,
};
std::string_view to_string(ExecutiveEventKind kind);

struct ExecutiveEvent {
  ExecutiveEventKind kind = ExecutiveEventKind::step_started;
  double t_s = 0;
  std::size_t step = 0;
  std::string label;  // the step's label, procedure or recovery id
};

struct ExecutiveTolerances {
  double arrival_horizontal_m = 1.5;
  double arrival_vertical_m = 0.5;
  double maneuver_climb_mps = 1.0;
};

struct ExecutiveStatus {
  bool has_plan = false;
  std::size_t step = 0;                       // index of the step being flown
  std::optional<std::string> procedure;       // running active-diagnosis procedure
  std::vector<std::string> completed_labels;  // labels of the steps completed, in order
  bool finished = false;                      // the plan's last step is done
  bool landed = false;
  bool parachute = false;
};

class Executive {
 public:
  Executive(const fml::CompiledModel& model, ExecutiveTolerances tolerances = {});

  // Offers a plan; it is adopted at the next safe point if `plan.validated`.
  void offer(const planning::Plan& plan, double t_s);

  // One tick: adopt a pending plan if safe, advance through steps, return the command.
  VehicleCommand step(const VehicleEstimate& estimate, double t_s);

  const ExecutiveStatus& status() const { return status_; }
  // Events since the last call, in order.
  std::vector<ExecutiveEvent> take_events();
  const planning::Plan* plan() const { return has_plan_ ? &plan_ : nullptr; }
  bool at_safe_point() const;

 private:
  enum class Phase { idle, flying, climbing, holding, returning, landing, done };

  void adopt(double t_s);
  void start_step(const VehicleEstimate& estimate, double t_s);
  void complete_step(double t_s);
  bool arrived(const VehicleEstimate& e, const planning::Position& target) const;
  void emit(ExecutiveEventKind kind, double t_s, std::string label = {});

  const fml::CompiledModel& model_;
  ExecutiveTolerances tolerances_;
  planning::Plan plan_;
  bool has_plan_ = false;
  std::optional<planning::Plan> pending_;
  Phase phase_ = Phase::idle;
  planning::Position maneuver_base_;
  double climb_m_ = 0, hold_s_ = 0, hold_until_s_ = 0;
  planning::Position hold_position_;
  ExecutiveStatus status_;
  std::vector<ExecutiveEvent> events_;
};

}  // namespace haven::runtime
