// `haven plan`: the Decision Maker on files (docs/cli/plan.md).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "apps/haven/command.hpp"
#include "apps/haven/plan_inputs.hpp"
#include "haven/core/file.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/planning/output.hpp"
#include "haven/planning/search.hpp"
#include "haven/validation/validate.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string model;
  std::vector<std::string> world;
  std::string mission;
  std::string state;
  std::string health;
  std::string aircraft;
  std::string search = "first";
  double deadline_ms = 0;
  std::size_t max_nodes = 200000;
  bool json = false;
  std::string trace_json;
  std::string trace_dot;
  std::string geojson;
  std::string qgc;
};

int run(const Options& o) {
  auto in = load_plan_inputs(o.model, o.world, o.mission, o.state, o.health, o.aircraft);
  if (!in) return report(in.error());
  PlanInputs& inputs = **in;

  planning::Options options;
  options.mode = o.search == "best" ? planning::SearchMode::best : planning::SearchMode::first;
  options.budget.max_nodes = o.max_nodes;
  // The CLI is the edge: it owns the clock and hands the planner a deadline (house rule 1).
  const double t0 = steady_clock_s();
  if (o.deadline_ms > 0) {
    options.budget.now_s = [t0] { return steady_clock_s() - t0; };
    options.budget.deadline_s = o.deadline_ms / 1000.0;
  }
  auto vopts =
      inputs.aircraft ? validation::options_for(*inputs.aircraft) : validation::ValidateOptions{};
  options.checker = validation::make_checker(*inputs.world, inputs.aircraft.get(), &inputs.model,
                                             &inputs.health, &inputs.state, vopts);
  const planning::Problem problem{inputs.model,     inputs.mission, inputs.state, inputs.health,
                                  *inputs.airspace, *inputs.energy, inputs.limits};
  const planning::Decision decision = planning::decide(problem, options);

  if (!o.trace_json.empty())
    if (int c = write_output(o.trace_json, planning::trace_to_json(decision, inputs.world.get()));
        c)
      return c;
  if (!o.trace_dot.empty())
    if (int c = write_output(o.trace_dot, planning::trace_to_dot(decision)); c) return c;
  if (!o.geojson.empty())
    if (int c = write_output(o.geojson, planning::routes_to_geojson(decision, *inputs.world)); c)
      return c;
  if (!o.qgc.empty()) {
    auto fp = planning::plan_to_flight_plan(decision.plan, *inputs.world);
    auto text = io::write_qgc_plan(*inputs.world, fp);
    if (!text) return report(text.error());
    if (int c = write_output(o.qgc, *text); c) return c;
  }
  return write_output("-", o.json ? planning::plan_to_json(decision, inputs.world.get())
                                  : planning::plan_to_text(decision));
}

const bool kRegistered = register_command(
    "plan", "Decide what to do: contingency search with active diagnosis (the DM)",
    [](CLI::App& cmd, Action& action) {
      auto o = std::make_shared<Options>();
      cmd.add_option("--model", o->model, "compiled model or FML YAML")->required();
      cmd.add_option("--world", o->world, "world sources (database, .plan, GeoJSON, …)")
          ->required()
          ->expected(1, -1);
      cmd.add_option("--mission", o->mission, "flight plan name in the world, or a mission file")
          ->required();
      cmd.add_option("--state", o->state, "STATE JSON (docs/formats/state.md)")->required();
      cmd.add_option("--health", o->health, "HEALTH JSON or `haven diagnose --json` output")
          ->required();
      cmd.add_option("--aircraft", o->aircraft, "aircraft profile (YAML)");
      cmd.add_option("--search", o->search, "first | best")
          ->check(CLI::IsMember({"first", "best"}));
      cmd.add_option("--deadline-ms", o->deadline_ms, "search deadline in milliseconds")
          ->check(CLI::NonNegativeNumber);
      cmd.add_option("--max-nodes", o->max_nodes, "search node budget");
      cmd.add_flag("--json", o->json, "print the plan as JSON (docs/formats/plan-json.md)");
      cmd.add_option("--trace-json", o->trace_json, "write the search trace as JSON");
      cmd.add_option("--trace-dot", o->trace_dot, "write the search tree as Graphviz DOT");
      cmd.add_option("--geojson", o->geojson, "write every route considered as GeoJSON");
      cmd.add_option("--qgc", o->qgc, "write the plan as a QGroundControl .plan");
      cmd.callback([&action, o] { action = [o] { return run(*o); }; });
    });

}  // namespace
}  // namespace haven::app
