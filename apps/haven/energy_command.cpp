// `haven energy`: replay an energy profile through the aircraft's battery model, nominal and
// pessimistic (docs/cli/energy.md).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/prognostics/energy.hpp"
#include "haven/prognostics/profile.hpp"

namespace haven::app {
namespace {

using namespace haven::prognostics;

struct Options {
  std::string aircraft;
  std::string profile;
  double start_soc = 1.0;
  double every_s = 10.0;
  double sample_dt_s = 1.0;
  bool json = false;
  std::string output = "-";
};

struct Run {
  std::string name;
  Limits limits;
  Prediction prediction;
  std::vector<Sample> trace;
};

// Safe: no event at all and a non-negative touchdown margin.
bool safe(const Prediction& p) { return !p.first_event && p.touchdown_margin_soc >= 0.0; }

double round_to(double x, double step) { return std::round(x / step) * step; }

nlohmann::ordered_json event_json(const Event& e, double t0) {
  return {{"kind", std::string(to_string(e.kind))},
          {"t_s", t0 + e.t_s},
          {"segment", e.segment},
          {"soc", e.soc_fraction},
          {"voltage_v", e.voltage_v},
          {"current_a", e.current_a}};
}

std::string to_json(const Aircraft& aircraft, const Profile& profile, double start_soc,
                    const std::vector<Run>& runs) {
  nlohmann::ordered_json out;
  out["aircraft"] = aircraft.name;
  out["profile_form"] = profile.form == ProfileForm::power ? "power" : "kinematic";
  out["start_t_s"] = profile.start_t_s;
  out["start_soc"] = start_soc;
  bool all_safe = true;
  nlohmann::ordered_json jruns = nlohmann::ordered_json::object();
  for (const Run& run : runs) {
    const Prediction& p = run.prediction;
    all_safe = all_safe && safe(p);
    nlohmann::ordered_json j;
    j["safe"] = safe(p);
    j["completed"] = p.completed;
    j["limits"] = {{"reserve_soc", run.limits.reserve_soc_fraction},
                   {"min_voltage_v", run.limits.min_voltage_v},
                   {"max_current_a", std::isfinite(run.limits.max_current_a)
                                         ? nlohmann::ordered_json(run.limits.max_current_a)
                                         : nlohmann::ordered_json(nullptr)},
                   {"touchdown_reserve_soc", run.limits.touchdown_reserve_soc_fraction},
                   {"hover_allowance_s", run.limits.hover_allowance_s}};
    j["start_soc"] = p.start_soc_fraction;
    j["end_t_s"] = profile.start_t_s + p.end_t_s;
    j["end_soc"] = p.end_soc_fraction;
    j["end_voltage_v"] = p.end_voltage_v;
    j["min_voltage_v"] = p.min_voltage_v;
    j["max_current_a"] = p.max_current_a;
    j["energy_j"] = p.energy_j;
    j["remaining_hover_s"] = p.remaining_hover_s;
    j["touchdown_margin_soc"] = p.touchdown_margin_soc;
    j["first_event"] = p.first_event ? event_json(*p.first_event, profile.start_t_s)
                                     : nlohmann::ordered_json(nullptr);
    std::vector<Event> events;
    for (const auto& e : p.events)
      if (e) events.push_back(*e);
    std::stable_sort(events.begin(), events.end(),
                     [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
    j["events"] = nlohmann::ordered_json::array();
    for (const Event& e : events) j["events"].push_back(event_json(e, profile.start_t_s));
    j["samples"] = nlohmann::ordered_json::array();
    for (const Sample& s : run.trace)
      j["samples"].push_back(
          {profile.start_t_s + s.t_s, s.soc_fraction, s.voltage_v, s.current_a, s.power_w});
    jruns[run.name] = std::move(j);
  }
  out["safe"] = all_safe;
  out["runs"] = std::move(jruns);
  return out.dump(2) + "\n";
}

std::string to_text(const Aircraft& aircraft, const Profile& profile, double start_soc,
                    double every_s, const std::vector<Run>& runs) {
  std::string out;
  out += fmt::format("{}: {} segments, {:.0f} s, start SoC {:.1f} %\n", aircraft.name,
                     profile.segments.size(), runs.front().prediction.end_t_s, 100 * start_soc);
  for (const Run& run : runs) {
    const Prediction& p = run.prediction;
    out += fmt::format("\n{} run ({}):\n", run.name, safe(p) ? "safe" : "UNSAFE");
    out += fmt::format("  start SoC {:.1f} %, end SoC {:.1f} % at t = {:.1f} s{}\n",
                       100 * p.start_soc_fraction, 100 * p.end_soc_fraction,
                       profile.start_t_s + p.end_t_s, p.completed ? "" : " (stopped)");
    out += fmt::format("  min loaded voltage {:.2f} V (limit {:.2f} V), max current {:.1f} A\n",
                       p.min_voltage_v, run.limits.min_voltage_v, p.max_current_a);
    out += fmt::format("  energy {:.1f} Wh, remaining hover {:.0f} s, touchdown margin {:+.1f} %\n",
                       p.energy_j / 3600.0, p.remaining_hover_s, 100 * p.touchdown_margin_soc);
    if (p.first_event)
      out += fmt::format("  first event: {} at t = {:.1f} s (SoC {:.1f} %, {:.2f} V, {:.1f} A)\n",
                         to_string(p.first_event->kind), profile.start_t_s + p.first_event->t_s,
                         100 * p.first_event->soc_fraction, p.first_event->voltage_v,
                         p.first_event->current_a);
    else
      out += "  first event: none\n";
    out += fmt::format("  {:>9} {:>7} {:>9} {:>9} {:>9}\n", "t_s", "soc_%", "voltage_v",
                       "current_a", "power_w");
    double next_s = -1.0;
    for (std::size_t i = 0; i < run.trace.size(); ++i) {
      const Sample& s = run.trace[i];
      const bool last = i + 1 == run.trace.size();
      if (s.t_s + 1e-9 < next_s && !last) continue;
      out +=
          fmt::format("  {:>9.1f} {:>7.2f} {:>9.3f} {:>9.2f} {:>9.1f}\n", profile.start_t_s + s.t_s,
                      100 * s.soc_fraction, s.voltage_v, s.current_a, s.power_w);
      next_s = round_to(s.t_s, every_s) + every_s;
    }
  }
  return out;
}

int run(const Options& opts) {
  if (!(opts.start_soc >= 0.0 && opts.start_soc <= 1.0))
    return report(core::Error{core::ErrorKind::usage, "--start-soc must be in [0, 1]", {}});
  if (!(opts.every_s > 0.0) || !(opts.sample_dt_s > 0.0) || !std::isfinite(opts.every_s) ||
      !std::isfinite(opts.sample_dt_s))
    return report(core::Error{core::ErrorKind::usage, "--every and --sample-dt must be > 0", {}});
  auto aircraft = load_aircraft(opts.aircraft);
  if (!aircraft) return report(aircraft.error());
  auto profile = load_profile(opts.profile);
  if (!profile) return report(profile.error());
  if (profile->form == ProfileForm::kinematic) {
    const double vmax = aircraft->speeds.max_speed_mps;
    for (const Segment& s : profile->segments)
      if (s.ground_speed_mps > vmax || s.climb_mps > aircraft->speeds.max_climb_mps ||
          -s.climb_mps > aircraft->speeds.max_descent_mps) {
        // Not an error: the model is still defined; say so.
        fmt::print(stderr, "haven: warning: the profile exceeds the aircraft's speed limits\n");
        break;
      }
  }
  const Predictor predictor = aircraft->predictor();
  PredictOptions options;
  options.sample_dt_s = opts.sample_dt_s;
  std::vector<Run> runs(2);
  runs[0].name = "nominal";
  runs[0].limits = aircraft->nominal_limits();
  runs[0].prediction = predictor.predict(profile->segments, opts.start_soc, runs[0].limits, {},
                                         options, &runs[0].trace);
  runs[1].name = "pessimistic";
  runs[1].limits = aircraft->pessimistic_limits();
  runs[1].prediction = predictor.predict(profile->segments, opts.start_soc, runs[1].limits,
                                         aircraft->uncertainty.corner(), options, &runs[1].trace);
  const std::string text = opts.json
                               ? to_json(*aircraft, *profile, opts.start_soc, runs)
                               : to_text(*aircraft, *profile, opts.start_soc, opts.every_s, runs);
  if (const int code = write_output(opts.output, text); code != 0) return code;
  return safe(runs[0].prediction) && safe(runs[1].prediction) ? 0 : 1;
}

const bool kRegistered = register_command(
    "energy", "Predict state of charge, voltage and current along an energy profile",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("--aircraft", opts->aircraft,
                     "aircraft profile (YAML, docs/formats/aircraft.md)")
          ->required();
      cmd.add_option("--profile", opts->profile,
                     "energy profile CSV: t_s,power_w or t_s,speed_mps,climb_mps[,wind_mps]")
          ->required();
      cmd.add_option("--start-soc", opts->start_soc,
                     "state of charge at the first row (default 1)");
      cmd.add_option("--every", opts->every_s, "spacing of the printed table, s (default 10)");
      cmd.add_option("--sample-dt", opts->sample_dt_s, "spacing of the samples, s (default 1)");
      cmd.add_flag("--json", opts->json, "print JSON (docs/formats/energy-profile.md)");
      cmd.add_option("-o,--output", opts->output, "write to this file instead of stdout");
      cmd.callback([&action, opts] { action = [opts] { return run(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
