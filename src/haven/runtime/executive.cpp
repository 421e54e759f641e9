#include "haven/runtime/executive.hpp"

#include <cmath>

namespace haven::runtime {

std::string_view to_string(ExecutiveEventKind kind) {
  switch (kind) {
    case ExecutiveEventKind::plan_adopted: return "plan_adopted";
    case ExecutiveEventKind::plan_rejected: return "plan_rejected";
    case ExecutiveEventKind::step_started: return "step_started";
    case ExecutiveEventKind::step_completed: return "step_completed";
    case ExecutiveEventKind::procedure_started: return "procedure_started";
    case ExecutiveEventKind::procedure_ended: return "procedure_ended";
    case ExecutiveEventKind::recovery_applied: return "recovery_applied";
    case ExecutiveEventKind::landed: return "landed";
    case ExecutiveEventKind::parachute_deployed: return "parachute_deployed";
    case ExecutiveEventKind::plan_finished: return "plan_finished";
  }
  return "?";
}

Executive::Executive(const fml::CompiledModel& model, ExecutiveTolerances tolerances)
    : model_(model), tolerances_(tolerances) {}

void Executive::offer(const planning::Plan& plan, double t_s) {
  if (!plan.validated) {
    emit(ExecutiveEventKind::plan_rejected, t_s, std::string(planning::to_string(plan.terminal)));
    return;
  }
  pending_ = plan;
}

bool Executive::at_safe_point() const {
  if (status_.parachute || status_.landed) return false;
  return phase_ == Phase::idle || phase_ == Phase::flying || phase_ == Phase::done;
}

std::vector<ExecutiveEvent> Executive::take_events() {
  std::vector<ExecutiveEvent> out;
  out.swap(events_);
  return out;
}

void Executive::emit(ExecutiveEventKind kind, double t_s, std::string label) {
  events_.push_back({kind, t_s, status_.step, std::move(label)});
}

void Executive::adopt(double t_s) {
  plan_ = std::move(*pending_);
  pending_.reset();
  has_plan_ = true;
  status_.has_plan = true;
  status_.step = 0;
  status_.finished = false;
  phase_ = Phase::idle;
  emit(ExecutiveEventKind::plan_adopted, t_s, std::string(planning::to_string(plan_.terminal)));
}

bool Executive::arrived(const VehicleEstimate& e, const planning::Position& target) const {
  return std::hypot(e.position.east_m - target.east_m, e.position.north_m - target.north_m) <=
             tolerances_.arrival_horizontal_m &&
         std::abs(e.position.alt_amsl_m - target.alt_amsl_m) <= tolerances_.arrival_vertical_m;
}

void Executive::start_step(const VehicleEstimate& estimate, double t_s) {
  const planning::Step& s = plan_.steps[status_.step];
  emit(ExecutiveEventKind::step_started, t_s, s.label);
  switch (s.kind) {
    case planning::StepKind::go_to: phase_ = Phase::flying; break;
    case planning::StepKind::maneuver: {
      climb_m_ = 0;
      hold_s_ = 0;
      for (const auto& r : model_.refinements)
        for (const auto& p : r.procedures)
          if (p.id == s.label) {
            climb_m_ = p.maneuver.climb_m;
            hold_s_ = p.maneuver.hold_s;
          }
      maneuver_base_ = estimate.position;
      phase_ = Phase::climbing;
      status_.procedure = s.label;
      emit(ExecutiveEventKind::procedure_started, t_s, s.label);
      break;
    }
    case planning::StepKind::reconfigure:
      emit(ExecutiveEventKind::recovery_applied, t_s, s.label);
      complete_step(t_s);
      break;
    case planning::StepKind::land: phase_ = Phase::landing; break;
    case planning::StepKind::deploy:
      status_.parachute = true;
      phase_ = Phase::done;
      emit(ExecutiveEventKind::parachute_deployed, t_s, s.label);
      break;
  }
}

void Executive::complete_step(double t_s) {
  const planning::Step& s = plan_.steps[status_.step];
  emit(ExecutiveEventKind::step_completed, t_s, s.label);
  status_.completed_labels.push_back(s.label);
  if (status_.step + 1 < plan_.steps.size()) {
    ++status_.step;
    phase_ = Phase::idle;
  } else {
    status_.finished = true;
    phase_ = Phase::done;
    emit(ExecutiveEventKind::plan_finished, t_s, std::string(planning::to_string(plan_.terminal)));
  }
}

VehicleCommand Executive::step(const VehicleEstimate& estimate, double t_s) {
  if (pending_ && at_safe_point()) adopt(t_s);
  VehicleCommand hold{CommandKind::hold, estimate.position, 0, 0};
  if (status_.parachute) return {CommandKind::deploy_parachute, estimate.position, 0, 0};
  if (!has_plan_ || status_.landed) return hold;
  if (phase_ == Phase::done) {
    hold.target = hold_position_;
    return hold;
  }
  // A step whose end is already reached (e.g. a goto to where the vehicle is) completes at
  // once; bound the loop by the number of steps.
  for (std::size_t guard = 0; guard <= plan_.steps.size(); ++guard) {
    if (phase_ == Phase::idle) start_step(estimate, t_s);
    if (phase_ == Phase::done) {
      hold_position_ = estimate.position;
      return status_.parachute
                 ? VehicleCommand{CommandKind::deploy_parachute, estimate.position, 0, 0}
                 : VehicleCommand{CommandKind::hold, estimate.position, 0, 0};
    }
    if (phase_ == Phase::idle) continue;  // a reconfigure step finished in start_step
    const planning::Step& s = plan_.steps[status_.step];
    switch (phase_) {
      case Phase::flying:
        if (arrived(estimate, s.position)) {
          complete_step(t_s);
          continue;
        }
        return {CommandKind::go_to, s.position, s.speed_mps, 0};
      case Phase::climbing: {
        planning::Position top = maneuver_base_;
        top.alt_amsl_m += climb_m_;
        if (arrived(estimate, top)) {
          phase_ = Phase::holding;
          hold_until_s_ = t_s + hold_s_;
          return {CommandKind::hold, top, 0, 0};
        }
        return {CommandKind::go_to, top, 0, tolerances_.maneuver_climb_mps};
      }
      case Phase::holding: {
        planning::Position top = maneuver_base_;
        top.alt_amsl_m += climb_m_;
        if (t_s + 1e-9 >= hold_until_s_) {
          phase_ = Phase::returning;
          return {CommandKind::go_to, maneuver_base_, 0, tolerances_.maneuver_climb_mps};
        }
        return {CommandKind::hold, top, 0, 0};
      }
      case Phase::returning:
        if (arrived(estimate, maneuver_base_)) {
          emit(ExecutiveEventKind::procedure_ended, t_s, *status_.procedure);
          status_.procedure.reset();
          complete_step(t_s);
          continue;
        }
        return {CommandKind::go_to, maneuver_base_, 0, tolerances_.maneuver_climb_mps};
      case Phase::landing:
        if (estimate.landed) {
          status_.landed = true;
          emit(ExecutiveEventKind::landed, t_s, s.label);
          complete_step(t_s);
          return {CommandKind::hold, estimate.position, 0, 0};
        }
        return {CommandKind::land, s.position, 0, 0};
      case Phase::idle:
      case Phase::done: break;
    }
  }
  return hold;
}

}  // namespace haven::runtime
