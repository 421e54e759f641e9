// haven simulate SCENARIO: one flight of the closed loop (haven/loop/closed_loop.hpp), printed
// as a timeline, as JSON, or as the bus log, and drawn as an HTML report (haven/report).
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "haven/loop/closed_loop.hpp"
#include "haven/report/flight_report.hpp"
#include "haven/sim/scenario.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string scenario;
  std::string report;
  std::string log;
  bool json = false;
  std::optional<std::uint64_t> seed;
};

// The report's view of a run: plain values, so that the report module knows nothing of the loop.
haven::report::FlightReport flight_report(const sim::Scenario& scenario,
                                          const loop::RunResult& run) {
  haven::report::FlightReport r;
  r.title = scenario.name;
  r.summary = {
      {"scenario", scenario.name},
      {"seed", std::to_string(scenario.seed)},
      {"outcome", std::string(loop::to_string(run.outcome))},
      {"landing site", run.site.empty() ? "-" : run.site},
      {"end", fmt::format("{:.1f} s", run.end_t_s)},
      {"final state of charge", fmt::format("{:.1f} %", run.final_soc * 100)},
      {"final position",
       fmt::format("{:.1f} m E, {:.1f} m N, {:.1f} m AMSL", run.final_position.east_m,
                   run.final_position.north_m, run.final_position.alt_amsl_m)},
      {"decisions", std::to_string(run.decisions)},
      {"plan changes offered", std::to_string(run.offered.size())},
      {"validator violations", std::to_string(run.validator_violations)},
  };
  for (std::size_t i = 0; i < run.adopted.size(); ++i)
    r.summary.push_back(
        {fmt::format("plan adopted {}", i + 1),
         fmt::format("t = {:.1f} s: {}{}", run.adopted[i].t_s, run.adopted[i].summary,
                     run.adopted[i].violations.empty()
                         ? ""
                         : fmt::format(" ({} violations)", run.adopted[i].violations.size()))});
  r.world = run.world;
  r.model = run.model;
  r.mode = run.mode;
  if (run.world) {
    if (const auto* plan = run.world->find_plan(scenario.mission)) {
      r.mission_name = plan->name;
      for (std::size_t i = 0; i < plan->waypoints.size(); ++i) {
        const auto& w = plan->waypoints[i];
        r.mission.push_back(
            {w.name.empty() ? std::to_string(i + 1) : w.name, w.enu.x(), w.enu.y()});
      }
    }
  }
  for (const auto& t : run.track)
    r.track.push_back({t.t_s, t.position.east_m, t.position.north_m, t.position.alt_amsl_m,
                       t.alt_agl_m, t.soc_fraction});
  for (const auto& e : run.events) r.events.push_back({e.t_s, e.kind, e.text});
  for (const auto& d : run.offered) r.decisions.push_back({d.t_s, d.decision});
  return r;
}

int simulate(const Options& opts) {
  auto scenario = sim::load_scenario(opts.scenario);
  if (!scenario) return report(scenario.error());
  if (opts.seed) scenario->seed = *opts.seed;
  loop::RunOptions run_options;
  run_options.keep_log = !opts.log.empty();
  auto result = loop::fly(*scenario, run_options);
  if (!result) return report(result.error());

  if (!opts.log.empty()) {
    std::string text;
    for (const auto& l : result->log_lines) text += l + "\n";
    if (int rc = write_output(opts.log, text); rc != 0) return rc;
  }
  if (!opts.report.empty()) {
    const auto html = haven::report::render_flight_report(flight_report(*scenario, *result));
    if (int rc = write_output(opts.report, html); rc != 0) return rc;
  }
  if (opts.json) {
    nlohmann::json j;
    j["format"] = "haven.simulation";
    j["version"] = 1;
    j["scenario"] = scenario->name;
    j["seed"] = scenario->seed;
    j["outcome"] = loop::to_string(result->outcome);
    j["site"] = result->site;
    j["end_t_s"] = std::round(result->end_t_s * 1000) / 1000;
    j["final_soc"] = std::round(result->final_soc * 10000) / 10000;
    j["final_position"] = {
        {"east_m", std::round(result->final_position.east_m * 100) / 100},
        {"north_m", std::round(result->final_position.north_m * 100) / 100},
        {"alt_amsl_m", std::round(result->final_position.alt_amsl_m * 100) / 100}};
    j["decisions"] = result->decisions;
    j["validator_violations"] = result->validator_violations;
    nlohmann::json events = nlohmann::json::array();
    for (const auto& e : result->events)
      events.push_back(
          {{"t_s", std::round(e.t_s * 1000) / 1000}, {"kind", e.kind}, {"text", e.text}});
    j["events"] = events;
    fmt::print("{}\n", j.dump(2));
  } else {
    fmt::print("scenario {} (seed {})\n", scenario->name, scenario->seed);
    for (const auto& e : result->events)
      fmt::print("  t = {:7.1f} s  {:<18} {}\n", e.t_s, e.kind, e.text);
    fmt::print("outcome: {}{}, {:.1f} s, state of charge {:.0f} %, {} decisions\n",
               loop::to_string(result->outcome), result->site.empty() ? "" : " at " + result->site,
               result->end_t_s, result->final_soc * 100, result->decisions);
  }
  return result->outcome == loop::Outcome::unsafe ? 1 : 0;
}

const bool kRegistered = register_command(
    "simulate", "Fly a scenario in closed loop: sim, monitors, diagnosis, decision, executive",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("scenario", opts->scenario, "Scenario file (docs/formats/scenario.md)")
          ->required();
      cmd.add_flag("--json", opts->json, "Print the events and the outcome as JSON");
      cmd.add_option("--report", opts->report,
                     "Write the flight as one self-contained HTML report (docs/formats/report.md)");
      cmd.add_option("--log", opts->log, "Write every bus message as JSON lines to this file");
      cmd.add_option("--seed", opts->seed, "Override the scenario's random seed");
      cmd.callback([&action, opts] { action = [opts] { return simulate(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
