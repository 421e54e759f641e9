// `haven validate`: the independent plan checker on files (docs/cli/validate.md).
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "apps/haven/plan_inputs.hpp"
#include "haven/core/file.hpp"
#include "haven/planning/output.hpp"
#include "haven/validation/validate.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string plan;
  std::vector<std::string> world;
  std::string aircraft;
  std::string health;
  std::string model;
  std::string state;
  double step_m = 2.0;
  bool json = false;
};

int run(const Options& o) {
  if (!o.health.empty() && o.model.empty())
    return report(core::Error{
        core::ErrorKind::usage, "--health needs --model (fault ids are the model's)", {}});
  auto in = load_plan_inputs(o.model, o.world, "", o.state, o.health, o.aircraft);
  if (!in) return report(in.error());
  auto text = core::read_text_file(o.plan);
  if (!text) return report(text.error());
  auto plan = planning::parse_plan_json(*text, o.plan, (*in)->world.get());
  if (!plan) return report(plan.error());
  auto vopts =
      (*in)->aircraft ? validation::options_for(*(*in)->aircraft) : validation::ValidateOptions{};
  vopts.step_m = o.step_m;
  const auto& inputs = **in;
  const auto rep = validation::validate(*plan, *inputs.world, inputs.aircraft.get(),
                                        o.model.empty() ? nullptr : &inputs.model,
                                        o.health.empty() ? nullptr : &inputs.health,
                                        o.state.empty() ? nullptr : &inputs.state, vopts);
  std::string out;
  if (o.json) {
    nlohmann::ordered_json j;
    j["format"] = "haven-validation";
    j["version"] = 1;
    j["safe"] = rep.ok();
    j["samples"] = rep.samples;
    auto vs = nlohmann::ordered_json::array();
    for (const auto& v : rep.violations) {
      nlohmann::ordered_json x;
      x["rule"] = v.rule;
      x["detail"] = v.detail;
      x["step"] = v.step;
      x["t_s"] = v.t_s;
      const auto ll = inputs.world->to_latlon(world::Point2{v.where.east_m, v.where.north_m});
      x["lat"] = ll.lat_deg;
      x["lon"] = ll.lon_deg;
      x["alt_amsl_m"] = v.where.alt_amsl_m;
      vs.push_back(x);
    }
    j["violations"] = vs;
    out = j.dump(2) + "\n";
  } else if (rep.ok()) {
    out = fmt::format("{}: safe ({} steps, {} samples checked)\n", o.plan, plan->steps.size(),
                      rep.samples);
  } else {
    out = fmt::format("{}: UNSAFE, {} violation(s)\n", o.plan, rep.violations.size());
    for (const auto& v : rep.violations)
      out += fmt::format("  step {}: {} at t={:.1f} s (e={:.1f} n={:.1f} alt={:.1f} m AMSL): {}\n",
                         v.step, v.rule, v.t_s, v.where.east_m, v.where.north_m, v.where.alt_amsl_m,
                         v.detail);
  }
  if (int c = write_output("-", out); c) return c;
  return rep.ok() ? 0 : 1;
}

const bool kRegistered = register_command(
    "validate", "Check a plan independently against the world, aircraft and health",
    [](CLI::App& cmd, Action& action) {
      auto o = std::make_shared<Options>();
      cmd.add_option("--plan", o->plan, "plan JSON (haven plan --json)")->required();
      cmd.add_option("--world", o->world, "world sources")->required()->expected(1, -1);
      cmd.add_option("--aircraft", o->aircraft, "aircraft profile (YAML): battery and limits");
      cmd.add_option("--health", o->health, "HEALTH JSON (needs --model)");
      cmd.add_option("--model", o->model, "compiled model or FML YAML");
      cmd.add_option("--state", o->state, "STATE JSON (recoveries already in use)");
      cmd.add_option("--step-m", o->step_m, "sampling step in metres")->check(CLI::PositiveNumber);
      cmd.add_flag("--json", o->json, "print the report as JSON");
      cmd.callback([&action, o] { action = [o] { return run(*o); }; });
    });

}  // namespace
}  // namespace haven::app
