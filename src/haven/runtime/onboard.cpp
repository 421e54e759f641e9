#include "haven/runtime/onboard.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "haven/planning/search.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/validation/validate.hpp"

namespace haven::runtime {

namespace {

diagnosis::TestResult to_diagnosis(monitor::TestResult r) {
  switch (r) {
    case monitor::TestResult::pass: return diagnosis::TestResult::pass;
    case monitor::TestResult::fail: return diagnosis::TestResult::fail;
    case monitor::TestResult::unknown: return diagnosis::TestResult::unknown;
  }
  return diagnosis::TestResult::unknown;
}

std::string waypoint_id(const world::FlightPlan& plan, std::size_t i) {
  const auto& w = plan.waypoints[i];
  return w.name.empty() ? fmt::format("wp{}", i) : w.name;
}

}  // namespace

core::Result<std::unique_ptr<Onboard>> Onboard::create(OnboardSetup setup, Bus& bus) {
  if (!setup.model || !setup.spec || !setup.aircraft || !setup.world)
    return core::fail(core::ErrorKind::usage,
                      "onboard: model, monitor spec, aircraft and world are all needed");
  if (setup.model->mode_index(setup.mode) == fml::kNone)
    return core::fail(core::ErrorKind::usage,
                      fmt::format("onboard: the model has no mode '{}'", setup.mode));
  auto monitor = monitor::Monitor::create(*setup.spec, setup.model.get());
  if (!monitor) return std::unexpected(monitor.error());
  std::unique_ptr<Onboard> onboard(new Onboard(std::move(setup), bus, std::move(*monitor)));
  return onboard;
}

Onboard::Onboard(OnboardSetup setup, Bus& bus, monitor::Monitor monitor)
    : setup_(std::move(setup)),
      energy_(*setup_.aircraft),
      battery_(std::make_shared<const prognostics::Predictor>(setup_.aircraft->predictor())),
      bus_(bus),
      monitor_(std::move(monitor)),
      reasoner_(*setup_.model, setup_.model->mode_index(setup_.mode)),
      executive_(*setup_.model),
      next_waypoint_(setup_.next_waypoint) {
  for (const auto& id : monitor_.test_ids())
    monitor_to_model_.push_back(setup_.model->test_index(id));

  bus_.subscribe<SensorFrame>([this](const SensorFrame& f, double) { last_frame_ = f; });
  bus_.subscribe<TestResults>([this](const TestResults& r, double t_s) {
    const auto& model = *setup_.model;
    for (std::size_t t = 0; t < r.results.size() && t < model.tests.size(); ++t) {
      if (!model.tests[t].active) {
        reasoner_.set_result(t, {r.results[t], t_s});
        continue;
      }
      // An active test: the verdict for the first step of an enabling procedure's run, kept.
      if (evidence_taken_.count(t) || r.results[t] == diagnosis::TestResult::unknown) continue;
      for (const auto& refinement : model.refinements) {
        for (const auto& p : refinement.procedures) {
          const auto start = procedure_start_step_.find(p.id);
          if (start == procedure_start_step_.end() || r.step < start->second) continue;
          if (std::find(p.enables.begin(), p.enables.end(), t) == p.enables.end()) continue;
          reasoner_.set_result(t, {r.results[t], t_s});
          evidence_taken_.insert(t);
          procedures_with_evidence_.insert(p.id);
        }
      }
    }
  });
  bus_.subscribe<DecisionReport>([this](const DecisionReport& d, double t_s) {
    if (d.offered) executive_.offer(d.decision.plan, t_s);
  });
  bus_.subscribe<ExecutiveReport>(
      [this](const ExecutiveReport& r, double) { on_executive_event(r.event); });
  bus_.subscribe<WorldUpdate>([this](const WorldUpdate& u, double) {
    if (u.world) setup_.world = u.world;
    if (u.mission) {
      setup_.mission = *u.mission;
      next_waypoint_ = 0;
    }
  });
}

void Onboard::on_executive_event(const ExecutiveEvent& e) {
  switch (e.kind) {
    case ExecutiveEventKind::procedure_started:
      running_procedure_ = e.label;
      procedure_start_step_[e.label] = monitor_.steps();
      break;
    case ExecutiveEventKind::procedure_ended:
      running_procedure_.reset();
      ++procedures_flown_[e.label];
      break;
    case ExecutiveEventKind::recovery_applied: recoveries_used_.push_back(e.label); break;
    case ExecutiveEventKind::step_completed:
      for (std::size_t i = next_waypoint_; i < setup_.mission.waypoints.size(); ++i) {
        if (waypoint_id(setup_.mission, i) == e.label) {
          next_waypoint_ = i + 1;
          break;
        }
      }
      break;
    default: break;
  }
}

void Onboard::monitor_step(double) {
  if (!last_frame_) return;
  const auto& spec = *setup_.spec;
  std::vector<monitor::Sample> samples(spec.inputs.size());
  for (const auto& [name, value] : last_frame_->signals) {
    if (auto i = spec.input_index(name)) {
      samples[*i] = std::isnan(value) ? monitor::Sample{0, monitor::Status::error}
                                      : monitor::Sample{value, monitor::Status::ok};
    }
  }
  // The executive is the source of the procedure signals (`ad_active_<procedure>`).
  for (const auto& refinement : setup_.model->refinements) {
    for (const auto& p : refinement.procedures) {
      if (auto i = spec.input_index("ad_active_" + p.id)) {
        samples[*i] = {running_procedure_ == p.id ? 1.0 : 0.0, monitor::Status::ok};
      }
    }
  }
  monitor_.step(samples);
  for (const auto& record : monitor_.test_records()) {
    TestResults out;
    out.step = record.step;
    out.results.assign(setup_.model->tests.size(), diagnosis::TestResult::unknown);
    for (std::size_t i = 0; i < record.results.size() && i < monitor_to_model_.size(); ++i) {
      if (monitor_to_model_[i] != fml::kNone)
        out.results[monitor_to_model_[i]] = to_diagnosis(record.results[i]);
    }
    bus_.publish(std::move(out));
  }
}

std::vector<diagnosis::ProcedureRef> Onboard::procedure_refs(
    const std::set<std::string>& ids) const {
  std::vector<diagnosis::ProcedureRef> refs;
  const auto& model = *setup_.model;
  for (std::size_t r = 0; r < model.refinements.size(); ++r)
    for (std::size_t p = 0; p < model.refinements[r].procedures.size(); ++p)
      if (ids.count(model.refinements[r].procedures[p].id)) refs.push_back({r, p});
  return refs;
}

void Onboard::diagnosis_step(double t_s) {
  std::set<std::string> active = procedures_with_evidence_;
  if (running_procedure_) active.insert(*running_procedure_);
  reasoner_.set_active_procedures(procedure_refs(active));
  diagnosis_ = reasoner_.diagnose(t_s);
  bus_.publish(HealthReport{*diagnosis_});
}

// The same decision as the plan being flown: the same ending, site, route and schemas. Step
// positions differ from cycle to cycle (the plan starts where the aircraft is now), so they do
// not count; re-offering such a plan would only restart the executive on the same path.
bool Onboard::same_as_flown(const planning::Plan& plan) const {
  const planning::Plan* flown = executive_.plan();
  if (!flown || executive_.status().finished) return false;
  if (flown->terminal != plan.terminal || flown->site != plan.site || flown->route != plan.route)
    return false;
  // The schemas still ahead of the executive: a prefix may have been flown already.
  const auto& a = flown->schemas;
  const auto& b = plan.schemas;
  return b.size() <= a.size() && std::equal(b.rbegin(), b.rend(), a.rbegin());
}

void Onboard::decision_step(double t_s) {
  if (!last_frame_) return;
  const auto& status = executive_.status();
  if (status.landed || status.parachute) return;
  const auto& model = *setup_.model;
  const auto& nav = last_frame_->nav;

  planning::State state;
  state.position = nav.position;
  state.ground_speed_mps = nav.ground_speed_mps;
  state.t_s = t_s;
  state.soc_fraction = last_frame_->soc_fraction;
  state.mode = setup_.mode;
  state.recoveries_used = recoveries_used_;
  state.procedures_flown = procedures_flown_;
  for (const auto& w : setup_.mission.waypoints) {
    if (std::hypot(w.enu.x() - nav.position.east_m, w.enu.y() - nav.position.north_m) <= 2.0 &&
        std::abs(w.alt_amsl_m - nav.position.alt_amsl_m) <= 1.5) {
      state.tags_here.assign(w.tags.begin(), w.tags.end());
      break;
    }
  }

  const planning::Mission mission = planning::mission_from_plan(setup_.mission, next_waypoint_);
  planning::Health health;
  if (diagnosis_) {
    health = planning::health_from_diagnosis(*diagnosis_, model);
  } else {
    health.labels.assign(model.faults.size(), planning::FaultLabel::good);
  }
  if (!airspace_ || airspace_world_ != setup_.world) {
    airspace_world_ = setup_.world;
    airspace_ = std::make_unique<planning::WorldAirspace>(*airspace_world_);
  }
  const planning::WorldAirspace& airspace = *airspace_;
  const planning::PrognosticsEnergy& energy = energy_;
  const planning::AircraftLimits limits = planning::limits_from_aircraft(*setup_.aircraft);

  planning::Options options;
  options.mode = setup_.search;
  options.budget.max_nodes = setup_.max_nodes;
  options.checker =
      validation::make_checker(*setup_.world, setup_.aircraft.get(), &model, &health, &state,
                               validation::options_for(*setup_.aircraft), battery_);
  const planning::Problem problem{model, mission, state, health, airspace, energy, limits};
  DecisionReport report;
  const double wall_start_s = setup_.wall_clock_s ? setup_.wall_clock_s() : 0.0;
  report.decision = planning::decide(problem, options);
  if (setup_.wall_clock_s) report.wall_s = setup_.wall_clock_s() - wall_start_s;
  ++decisions_;
  // No plan is offered while a maneuver is flown: the executive could not adopt it before the
  // maneuver ends, and by then the evidence it brings has changed the health.
  report.offered =
      !running_procedure_ && report.decision.plan.validated && !same_as_flown(report.decision.plan);
  bus_.publish(std::move(report));
}

void Onboard::executive_step(double t_s) {
  if (!last_frame_) return;
  bus_.publish(CommandMessage{executive_.step(last_frame_->nav, t_s)});
  for (auto& e : executive_.take_events()) bus_.publish(ExecutiveReport{std::move(e)});
}

}  // namespace haven::runtime
