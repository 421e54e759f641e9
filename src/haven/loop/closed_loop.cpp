#include "haven/loop/closed_loop.hpp"

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/diagnosis/reasoner.hpp"
#include "haven/fml/load.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/monitor/parse.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/runtime/onboard.hpp"
#include "haven/runtime/scheduler.hpp"
#include "haven/sim/power.hpp"
#include "haven/sim/sensors.hpp"
#include "haven/sim/vehicle.hpp"
#include "haven/validation/validate.hpp"
#include "haven/world/load.hpp"

namespace haven::loop {

std::string_view to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::mission_complete: return "mission_complete";
    case Outcome::diverted: return "diverted";
    case Outcome::landed_now: return "landed_now";
    case Outcome::landed: return "landed";
    case Outcome::parachute: return "parachute";
    case Outcome::unsafe: return "unsafe";
    case Outcome::timeout: return "timeout";
  }
  return "timeout";
}

namespace {

std::string labels_text(const diagnosis::Diagnosis& d, const fml::CompiledModel& m,
                        diagnosis::Label label) {
  std::string out;
  for (std::size_t f = 0; f < d.faults.size(); ++f)
    if (d.faults[f].label == label) out += (out.empty() ? "" : ", ") + m.faults[f].id;
  return out;
}

std::string groups_text(const diagnosis::Diagnosis& d, const fml::CompiledModel& m) {
  std::string out;
  for (const auto& g : d.groups) {
    if (g.faults.size() < 2) continue;
    std::string members;
    for (auto f : g.faults) members += (members.empty() ? "" : ", ") + m.faults[f].id;
    out += (out.empty() ? "" : "; ") + fmt::format("{{{}}}", members);
    if (!g.procedures.empty()) {
      const auto& p = g.procedures.front().procedure;
      out += " → " + m.refinements[p.refinement].procedures[p.procedure].id;
    }
  }
  return out;
}

std::string plan_text(const planning::Plan& p) {
  std::string schemas;
  for (const auto& s : p.schemas) schemas += (schemas.empty() ? "" : " ") + s;
  std::string out = fmt::format("{} [{}]", planning::to_string(p.terminal), schemas);
  if (!p.site.empty()) out += " to " + p.site;
  return out;
}

}  // namespace

core::Result<RunResult> fly(const sim::Scenario& scenario, const RunOptions& options) {
  const bool keep_log = options.keep_log;
  auto model = fml::load_compiled_model(scenario.model);
  if (!model) return std::unexpected(model.error());
  auto spec = monitor::read_spec(scenario.monitors.string());
  if (!spec) return std::unexpected(spec.error());
  auto world = world::load_world(scenario.world);
  if (!world) return std::unexpected(world.error());
  auto aircraft = prognostics::load_aircraft(scenario.aircraft.string());
  if (!aircraft) return std::unexpected(aircraft.error());
  const world::FlightPlan* plan = world->find_plan(scenario.mission);
  if (!plan)
    return core::fail(core::ErrorKind::usage,
                      fmt::format("{}: the world has no flight plan '{}'", scenario.file.string(),
                                  scenario.mission));
  if (plan->waypoints.empty() || scenario.start_waypoint >= plan->waypoints.size())
    return core::fail(
        core::ErrorKind::usage,
        fmt::format("{}: start waypoint {} is not in the mission ({} waypoints)",
                    scenario.file.string(), scenario.start_waypoint, plan->waypoints.size()));

  auto shared_world = std::make_shared<const world::World>(std::move(*world));
  runtime::OnboardSetup setup;
  setup.model = std::make_shared<const fml::CompiledModel>(std::move(*model));
  setup.spec = std::make_shared<const monitor::Spec>(std::move(*spec));
  setup.aircraft = std::make_shared<const prognostics::Aircraft>(std::move(*aircraft));
  setup.world = shared_world;
  setup.mission = *plan;
  setup.next_waypoint = scenario.start_waypoint + 1;
  setup.search =
      scenario.search == "best" ? planning::SearchMode::best : planning::SearchMode::first;
  setup.max_nodes = scenario.search_max_nodes;
  const auto& model_ref = *setup.model;
  const auto& aircraft_ref = *setup.aircraft;

  // The sim's frame: the world's ENU horizontally, up = height above the take-off point.
  const auto& start_wp = plan->waypoints[scenario.start_waypoint];
  const double home_amsl_m = shared_world->terrain_amsl_m(start_wp.enu);
  std::shared_ptr<const world::World> truth_world = shared_world;
  const auto ground_up_m = [&](const core::Enu& p) {
    return truth_world->terrain_amsl_m(world::Point2(p.east_m, p.north_m)) - home_amsl_m;
  };

  sim::VehicleLimits limits;
  limits.max_speed_mps =
      aircraft_ref.speeds.max_speed_mps > 0 ? aircraft_ref.speeds.max_speed_mps : 15;
  limits.max_climb_mps =
      aircraft_ref.speeds.max_climb_mps > 0 ? aircraft_ref.speeds.max_climb_mps : 3;
  limits.max_descent_mps =
      aircraft_ref.speeds.max_descent_mps > 0 ? aircraft_ref.speeds.max_descent_mps : 2;
  sim::VehicleState initial;
  initial.position = {start_wp.enu.x(), start_wp.enu.y(), start_wp.alt_amsl_m - home_amsl_m};
  sim::Multirotor vehicle(limits, initial);
  std::vector<sim::SensorFault> sensor_faults;
  for (const auto& f : scenario.faults)
    if (f.kind == sim::TruthFaultKind::sensor) sensor_faults.push_back(f.sensor);
  sim::SensorSuite sensors(scenario.noise, sensor_faults, scenario.seed);
  sim::PowerPlant power(aircraft_ref.rotorcraft, aircraft_ref.battery, scenario.start_soc_fraction);

  RunResult result;
  result.model = setup.model;
  result.world = shared_world;
  result.mode = setup.mode;
  setup.wall_clock_s = options.wall_clock_s;

  runtime::Bus bus;
  auto onboard = runtime::Onboard::create(std::move(setup), bus);
  if (!onboard) return std::unexpected(onboard.error());
  runtime::Onboard& ob = **onboard;

  const auto event = [&](double t, std::string kind, std::string text) {
    result.events.push_back({t, std::move(kind), std::move(text)});
  };

  // Every plan the executive adopts is checked again by the validator against the world of that
  // moment (a ground message may have arrived since the decision) and the latest health.
  planning::Health latest_health;
  std::vector<std::string> recoveries_used;  // the executive's, as the DM sees them
  latest_health.labels.assign(model_ref.faults.size(), planning::FaultLabel::good);
  const auto validate_options = validation::options_for(aircraft_ref);
  const auto recheck = [&](double t_s, const planning::Plan& plan) {
    planning::State start;
    start.position = plan.start;
    start.t_s = plan.start_t_s;
    start.soc_fraction = plan.start_soc;
    start.ground_speed_mps = plan.start_ground_speed_mps;
    start.mode = result.mode;
    start.recoveries_used = recoveries_used;
    const auto report = validation::validate(plan, *truth_world, &aircraft_ref, &model_ref,
                                             &latest_health, &start, validate_options);
    AdoptedPlan adopted{t_s, plan_text(plan), {}};
    for (const auto& v : report.violations)
      adopted.violations.push_back({v.rule, v.detail, v.where, v.t_s});
    result.validator_violations += adopted.violations.size();
    for (const auto& v : adopted.violations)
      event(t_s, "violation", fmt::format("{}: {}", v.check, v.detail));
    result.adopted.push_back(std::move(adopted));
  };

  // What the on-board side did, as events of the timeline (and every message for the log).
  std::vector<bool> test_failed(model_ref.tests.size(), false);
  std::string last_bad, last_groups, last_plan;
  runtime::VehicleCommand command;
  bus.tap([&](const runtime::Envelope& e) {
    if (keep_log) {
      nlohmann::json line{
          {"seq", e.sequence}, {"t_s", std::round(e.t_s * 1000) / 1000}, {"topic", e.topic}};
      if (e.topic == runtime::ExecutiveReport::kTopic) {
        const auto& r = std::any_cast<const runtime::ExecutiveReport&>(e.payload);
        line["event"] = runtime::to_string(r.event.kind);
        line["label"] = r.event.label;
      } else if (e.topic == runtime::DecisionReport::kTopic) {
        const auto& r = std::any_cast<const runtime::DecisionReport&>(e.payload);
        line["plan"] = plan_text(r.decision.plan);
        line["offered"] = r.offered;
      } else if (e.topic == runtime::TestResults::kTopic) {
        const auto& r = std::any_cast<const runtime::TestResults&>(e.payload);
        nlohmann::json results = nlohmann::json::object();
        for (std::size_t t = 0; t < r.results.size(); ++t)
          if (r.results[t] != diagnosis::TestResult::unknown)
            results[model_ref.tests[t].id] = std::string(diagnosis::to_string(r.results[t]));
        line["step"] = r.step;
        line["results"] = results;
      } else if (e.topic == runtime::HealthReport::kTopic) {
        const auto& r = std::any_cast<const runtime::HealthReport&>(e.payload);
        line["bad"] = labels_text(r.diagnosis, model_ref, diagnosis::Label::bad);
        line["groups"] = groups_text(r.diagnosis, model_ref);
      } else if (e.topic == runtime::SensorFrame::kTopic) {
        const auto& f = std::any_cast<const runtime::SensorFrame&>(e.payload);
        for (const auto& [name, value] : f.signals)
          line[name] = std::isfinite(value) ? nlohmann::json(std::round(value * 1000) / 1000)
                                            : nlohmann::json();
        line["soc"] = std::round(f.soc_fraction * 10000) / 10000;
      } else if (e.topic == runtime::CommandMessage::kTopic) {
        const auto& c = std::any_cast<const runtime::CommandMessage&>(e.payload);
        line["command"] = static_cast<int>(c.command.kind);
      }
      result.log_lines.push_back(line.dump());
    }
    if (e.topic == runtime::TestResults::kTopic) {
      const auto& r = std::any_cast<const runtime::TestResults&>(e.payload);
      for (std::size_t t = 0; t < r.results.size(); ++t) {
        if (r.results[t] == diagnosis::TestResult::fail && !test_failed[t]) {
          test_failed[t] = true;
          event(e.t_s, "test_failed", model_ref.tests[t].id);
        }
      }
    } else if (e.topic == runtime::HealthReport::kTopic) {
      const auto& r = std::any_cast<const runtime::HealthReport&>(e.payload);
      latest_health = planning::health_from_diagnosis(r.diagnosis, model_ref);
      const auto bad = labels_text(r.diagnosis, model_ref, diagnosis::Label::bad);
      const auto groups = groups_text(r.diagnosis, model_ref);
      if (groups != last_groups && !groups.empty()) event(e.t_s, "ambiguity", groups);
      if (bad != last_bad && !bad.empty()) event(e.t_s, "diagnosed", "BAD: " + bad);
      last_bad = bad;
      last_groups = groups;
    } else if (e.topic == runtime::DecisionReport::kTopic) {
      const auto& r = std::any_cast<const runtime::DecisionReport&>(e.payload);
      if (options.wall_clock_s) result.decision_wall_s.push_back(r.wall_s);
      if (r.offered) result.offered.push_back({e.t_s, r.decision});
      const auto text = plan_text(r.decision.plan);
      if (r.offered && text != last_plan) {
        event(e.t_s, "decision", text);
        last_plan = text;
      }
    } else if (e.topic == runtime::ExecutiveReport::kTopic) {
      const auto& r = std::any_cast<const runtime::ExecutiveReport&>(e.payload);
      using K = runtime::ExecutiveEventKind;
      switch (r.event.kind) {
        case K::plan_adopted:
          event(e.t_s, "plan_adopted", r.event.label);
          if (const auto* adopted = ob.executive().plan()) recheck(e.t_s, *adopted);
          break;
        case K::procedure_started: event(e.t_s, "procedure_started", r.event.label); break;
        case K::procedure_ended: event(e.t_s, "procedure_ended", r.event.label); break;
        case K::recovery_applied:
          recoveries_used.push_back(r.event.label);
          event(e.t_s, "recovery", r.event.label);
          break;
        case K::landed: event(e.t_s, "landed", r.event.label); break;
        case K::parachute_deployed: event(e.t_s, "parachute", ""); break;
        case K::plan_rejected: event(e.t_s, "plan_rejected", r.event.label); break;
        default: break;
      }
    } else if (e.topic == runtime::CommandMessage::kTopic) {
      command = std::any_cast<const runtime::CommandMessage&>(e.payload).command;
    }
  });

  // The truth: faults and ground messages at their times.
  std::size_t next_fault = 0, next_message = 0;
  const auto to_sim = [&](const planning::Position& p) {
    return core::Enu{p.east_m, p.north_m, p.alt_amsl_m - home_amsl_m};
  };
  bool exhausted = false;
  constexpr double kTrackPeriodS = 1.0;
  double next_track_t_s = 0;
  const auto sample_track = [&](const sim::VehicleState& v) {
    result.track.push_back({v.t_s,
                            {v.position.east_m, v.position.north_m, v.position.up_m + home_amsl_m},
                            v.position.up_m - ground_up_m(v.position),
                            power.state().soc_fraction});
  };
  const double cruise =
      aircraft_ref.speeds.cruise_speed_mps > 0 ? aircraft_ref.speeds.cruise_speed_mps : 5;
  const double landing_rate =
      aircraft_ref.speeds.landing_descent_mps > 0 ? aircraft_ref.speeds.landing_descent_mps : 0.7;

  const auto vehicle_tick = [&](double t) {
    while (next_fault < scenario.faults.size() && scenario.faults[next_fault].at_s <= t + 1e-9) {
      const auto& f = scenario.faults[next_fault++];
      switch (f.kind) {
        case sim::TruthFaultKind::sensor:
          event(
              t, "fault_injected",
              fmt::format("{} {}", sim::to_string(f.sensor.sensor), sim::to_string(f.sensor.kind)));
          break;
        case sim::TruthFaultKind::battery_weak:
          power.weaken_battery(f.capacity_factor, f.resistance_factor);
          event(t, "fault_injected", "battery weak");
          break;
        case sim::TruthFaultKind::motor_loss:
          power.lose_motor();
          vehicle.degrade(0.7);
          event(t, "fault_injected", "motor lost");
          break;
      }
    }
    while (next_message < scenario.messages.size() &&
           scenario.messages[next_message].at_s <= t + 1e-9) {
      const auto& m = scenario.messages[next_message++];
      world::WorldData data = truth_world->data();
      runtime::WorldUpdate update;
      if (m.kind == sim::GroundMessageKind::close_site) {
        for (auto& s : data.sites)
          if (s.id == m.site) s.open = false;
        update.what = "landing site closed: " + m.site;
      } else {
        auto more = io::read_world_file(m.file);
        if (!more) {
          event(t, "ground_message_rejected", more.error().message);
          continue;
        }
        if (m.kind == sim::GroundMessageKind::reserve_volumes) {
          for (auto& v : more->volumes) data.volumes.push_back(v);
          update.what = fmt::format("{} volume(s) reserved ({})", more->volumes.size(),
                                    m.file.filename().string());
        } else {
          data.plans.insert(data.plans.begin(), more->plans.begin(), more->plans.end());
          update.what = "new mission (" + m.file.filename().string() + ")";
        }
      }
      auto rebuilt = world::World::build(std::move(data));
      if (!rebuilt) {
        event(t, "ground_message_rejected", rebuilt.error().message);
        continue;
      }
      truth_world = std::make_shared<const world::World>(std::move(*rebuilt));
      update.world = truth_world;
      if (m.kind == sim::GroundMessageKind::new_mission) {
        if (const auto* p = truth_world->find_plan(m.mission)) update.mission = *p;
      }
      event(t, "ground_message", update.what);
      bus.publish(std::move(update));
    }

    // Fly the last command.
    const auto& s = vehicle.state();
    const double before_up = s.velocity.up_m;
    sim::VelocityCommand v;
    switch (command.kind) {
      case runtime::CommandKind::go_to: {
        const double speed = command.speed_mps > 0 ? command.speed_mps : cruise;
        const double climb = command.climb_mps > 0 ? command.climb_mps : limits.max_climb_mps;
        v = sim::velocity_toward(s.position, to_sim(command.target), speed, climb,
                                 vehicle.limits());
        break;
      }
      case runtime::CommandKind::hold:
        v = sim::velocity_toward(s.position, to_sim(command.target), 1.0, 1.0, vehicle.limits());
        break;
      case runtime::CommandKind::land: {
        core::Enu target = to_sim(command.target);
        v = sim::velocity_toward(s.position, target, 1.0, 1.0, vehicle.limits());
        v.up_mps =
            std::hypot(target.east_m - s.position.east_m, target.north_m - s.position.north_m) < 1.0
                ? -landing_rate
                : 0.0;
        break;
      }
      case runtime::CommandKind::deploy_parachute: vehicle.deploy_parachute(); break;
    }
    if (exhausted && !vehicle.state().landed) vehicle.deploy_parachute();  // no power: it falls
    vehicle.step(v, scenario.dt_s, ground_up_m(s.position));
    const auto& after = vehicle.state();
    if (!after.landed && !after.parachute_deployed) {
      const sim::Wind wind = scenario.wind;
      const auto& battery =
          power.step(vehicle.airspeed_mps(wind), after.velocity.up_m, scenario.dt_s);
      if (battery.exhausted && !exhausted) {
        exhausted = true;
        event(t, "battery_exhausted", "the pack cannot deliver the power");
      }
    }
    const double accel_up = (after.velocity.up_m - before_up) / scenario.dt_s;
    const auto reading = sensors.read(after, ground_up_m(after.position), accel_up);

    runtime::SensorFrame frame;
    frame.t_s = t;
    frame.signals = {{"alt_baro_m", reading.alt_baro_m},
                     {"alt_gps_m", reading.alt_gps_m},
                     {"alt_lidar_m", reading.alt_lidar_m},
                     {"mode_auto", 1.0},
                     {"hdg_achieved", 1.0},
                     {"hdg_changed", 0.0},
                     {"gps_fix", std::isfinite(reading.alt_gps_m) ? 1.0 : 0.0}};
    frame.nav.position = {after.position.east_m, after.position.north_m,
                          after.position.up_m + home_amsl_m};
    frame.nav.ground_speed_mps = std::hypot(after.velocity.east_m, after.velocity.north_m);
    frame.nav.landed = after.landed;
    frame.soc_fraction = power.state().soc_fraction;
    if (t + 1e-9 >= next_track_t_s) {
      sample_track(after);
      next_track_t_s += kTrackPeriodS;
    }
    bus.publish(std::move(frame));
  };

  runtime::Scheduler scheduler(scenario.dt_s);
  const auto with_dispatch = [&](auto app) {
    return [&bus, app](double t) {
      bus.set_time(t);
      app(t);
      bus.dispatch();
    };
  };
  scheduler.add("vehicle", scenario.dt_s, 0, with_dispatch(vehicle_tick));
  scheduler.add("monitor", 1.0, 0, with_dispatch([&](double t) { ob.monitor_step(t); }));
  scheduler.add("diagnosis", 2.0, 0.1, with_dispatch([&](double t) { ob.diagnosis_step(t); }));
  scheduler.add("decision", 2.0, 0.2, with_dispatch([&](double t) { ob.decision_step(t); }));
  scheduler.add("executive", scenario.dt_s, 0,
                with_dispatch([&](double t) { ob.executive_step(t); }));

  const auto done = [&] {
    const auto& st = ob.executive().status();
    const auto& vs = vehicle.state();
    if (vs.landed) return true;
    if (st.finished && ob.executive().plan() &&
        ob.executive().plan()->terminal == planning::Terminal::mission_complete &&
        ob.next_waypoint() >= ob.mission().waypoints.size())
      return true;
    return false;
  };
  scheduler.run(scenario.duration_s, done);

  const auto& vs = vehicle.state();
  if (result.track.empty() || result.track.back().t_s < vs.t_s) sample_track(vs);  // the end
  result.end_t_s = vs.t_s;
  result.final_soc = power.state().soc_fraction;
  result.final_position = {vs.position.east_m, vs.position.north_m, vs.position.up_m + home_amsl_m};
  result.decisions = ob.decisions();
  const auto* flown = ob.executive().plan();
  if (vs.parachute_deployed) {
    result.outcome = exhausted ? Outcome::unsafe : Outcome::parachute;
  } else if (vs.landed) {
    if (flown && flown->terminal == planning::Terminal::divert) {
      result.outcome = Outcome::diverted;
      result.site = flown->site;
    } else if (flown && flown->terminal == planning::Terminal::land_now) {
      result.outcome = Outcome::landed_now;
    } else {
      result.outcome = Outcome::landed;
    }
  } else if (done()) {
    result.outcome = Outcome::mission_complete;
  }
  if (exhausted || result.validator_violations > 0) result.outcome = Outcome::unsafe;
  event(result.end_t_s, "end",
        std::string(to_string(result.outcome)) + (result.site.empty() ? "" : " at " + result.site));
  return result;
}

}  // namespace haven::loop
