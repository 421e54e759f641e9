// `haven monitor`: limit checks, filters and temporal logic over a recorded trace, and the test
// results they give (docs/cli/monitor.md).
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "haven/fml/load.hpp"
#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"
#include "haven/monitor/replay.hpp"
#include "haven/monitor/trace.hpp"

namespace haven::app {
namespace {

using namespace haven::monitor;

struct Options {
  std::string spec;
  std::string trace;
  std::string model;
  bool json = false;
  std::string format;  // "", "json", "r2u2", "text"
  std::string output = "-";
  std::string tests_out;
  std::optional<std::int64_t> tests_at;
  std::string check_spec;
};

template <typename V>
struct Run {
  std::int64_t from = 0, to = 0;
  V value{};
};

template <typename V>
void extend(std::vector<Run<V>>& runs, std::int64_t step, V value) {
  if (!runs.empty() && runs.back().value == value && runs.back().to + 1 == step) {
    runs.back().to = step;
  } else {
    runs.push_back({step, step, value});
  }
}

template <typename V, typename F>
void print_runs(std::string& out, const std::vector<Run<V>>& runs, F name) {
  if (runs.empty()) out += "  (no steps)\n";
  for (const auto& r : runs) {
    if (r.from == r.to) {
      out += fmt::format("  step {}: {}\n", r.from, name(r.value));
    } else {
      out += fmt::format("  steps {}-{}: {}\n", r.from, r.to, name(r.value));
    }
  }
}

std::string r2u2_letter(Truth t) { return t == Truth::yes ? "T" : t == Truth::no ? "F" : "U"; }

nlohmann::json results_object(const std::vector<std::string>& ids, const TestRecord& rec) {
  nlohmann::json obj = nlohmann::json::object();
  for (std::size_t i = 0; i < ids.size(); ++i) obj[ids[i]] = std::string(to_string(rec.results[i]));
  return obj;
}

int load_spec_and_model(const std::string& spec_path, const std::string& model_path,
                        std::optional<Spec>& spec, std::optional<fml::CompiledModel>& model,
                        core::Diagnostics& warnings) {
  auto s = read_spec(spec_path, &warnings);
  if (!s) return report(s.error());
  spec = std::move(*s);
  if (!model_path.empty()) {
    auto m = fml::load_compiled_model(model_path);
    if (!m) return report(m.error());
    model = std::move(*m);
  }
  return 0;
}

int run_check(const Options& opts) {
  std::optional<Spec> spec;
  std::optional<fml::CompiledModel> model;
  core::Diagnostics warnings;
  if (int rc = load_spec_and_model(opts.check_spec, opts.model, spec, model, warnings); rc != 0)
    return rc;
  auto mon = Monitor::create(*spec, model ? &*model : nullptr);
  if (!mon) return report(mon.error());
  if (model) warnings.append(validate_bindings(*spec, *model));
  if (!warnings.empty()) fmt::print(stderr, "{}", warnings.format_all());
  std::int64_t horizon = 0;
  for (std::size_t f = 0; f < spec->formulas.size(); ++f)
    horizon = std::max(horizon, mon->horizon(f));
  std::string out = fmt::format(
      "{}: ok: {} inputs, {} formulas (largest horizon {} steps), {} watchpoints, {} "
      "actionpoints, {} test bindings{}\n",
      opts.check_spec, spec->inputs.size(), spec->formulas.size(), horizon,
      spec->watchpoints.size(), spec->actionpoints.size(), spec->bindings.size(),
      model ? fmt::format(" (checked against {})", opts.model) : "");
  return write_output(opts.output, out);
}

int run(const Options& opts) {
  if (!opts.check_spec.empty()) return run_check(opts);
  if (opts.spec.empty() || opts.trace.empty())
    return report(core::Error{core::ErrorKind::usage,
                              "monitor needs --spec SPEC and --trace TRACE.csv (or: monitor check "
                              "SPEC)",
                              {}});
  std::string format = opts.format;
  if (opts.json) {
    if (!format.empty() && format != "json")
      return report(core::Error{core::ErrorKind::usage, "--json and --format disagree", {}});
    format = "json";
  }
  if (format.empty()) format = "text";
  if (format != "text" && format != "json" && format != "r2u2")
    return report(
        core::Error{core::ErrorKind::usage,
                    fmt::format("unknown --format '{}': expected text, json or r2u2", format),
                    {}});
  if (opts.tests_at && opts.tests_out.empty())
    return report(core::Error{core::ErrorKind::usage, "--tests-at needs --tests-out FILE", {}});

  std::optional<Spec> spec;
  std::optional<fml::CompiledModel> model;
  core::Diagnostics warnings;
  if (int rc = load_spec_and_model(opts.spec, opts.model, spec, model, warnings); rc != 0)
    return rc;
  const auto types = input_types(*spec);
  auto trace = read_trace_csv(opts.trace, &types);
  if (!trace) return report(trace.error());
  auto mon = Monitor::create(*spec, model ? &*model : nullptr);
  if (!mon) return report(mon.error());
  if (model) warnings.append(validate_bindings(*spec, *model));
  if (!warnings.empty()) fmt::print(stderr, "{}", warnings.format_all());
  if (opts.tests_at && (*opts.tests_at < 0 || *opts.tests_at >= trace->step_count()))
    return report(core::Error{core::ErrorKind::usage,
                              fmt::format("--tests-at {} is outside the trace (steps 0-{})",
                                          *opts.tests_at, trace->step_count() - 1),
                              {}});

  const auto& ids = mon->test_ids();
  std::string out, tests_out;
  std::optional<std::string> tests_at_object;
  std::vector<std::vector<Run<Truth>>> formula_runs(spec->formulas.size());
  std::vector<Run<Truth>> r2u2_open(spec->formulas.size());
  std::vector<bool> r2u2_has(spec->formulas.size(), false);
  std::vector<std::vector<Run<LcState>>> action_runs(spec->actionpoints.size());
  std::vector<std::vector<Run<TestResult>>> test_runs(ids.size());
  const bool json_records = format == "json" && (model || !spec->bindings.empty());

  auto after = [&](std::int64_t step) {
    if (step < trace->step_count())  // after finish() there is no new limit-check state
      for (std::size_t a = 0; a < spec->actionpoints.size(); ++a)
        extend(action_runs[a], step, mon->actionpoint_state(a));
    for (const FormulaVerdict& v : mon->verdicts()) {
      const Formula& f = spec->formulas[v.formula];
      if (format == "json") {
        nlohmann::json line = {{"formula", f.label},
                               {"step", v.step},
                               {"t_s", step_time_s(*trace, v.step)},
                               {"verdict", std::string(to_string(v.truth))}};
        out += line.dump() + "\n";
      } else if (format == "r2u2") {
        // R2U2's aggregated output: one line per run of equal verdicts, at its last step.
        if (r2u2_has[v.formula] && r2u2_open[v.formula].value != v.truth) {
          out += fmt::format("{}:{},{}\n", f.label, r2u2_open[v.formula].to,
                             r2u2_letter(r2u2_open[v.formula].value));
          r2u2_has[v.formula] = false;
        }
        if (!r2u2_has[v.formula]) r2u2_open[v.formula] = {v.step, v.step, v.truth};
        r2u2_open[v.formula].to = v.step;
        r2u2_has[v.formula] = true;
      } else {
        extend(formula_runs[v.formula], v.step, v.truth);
      }
    }
    for (const TestRecord& rec : mon->test_records()) {
      nlohmann::json results = results_object(ids, rec);
      nlohmann::json line = {
          {"step", rec.step}, {"t_s", step_time_s(*trace, rec.step)}, {"results", results}};
      if (json_records) out += line.dump() + "\n";
      if (!opts.tests_out.empty()) tests_out += line.dump() + "\n";
      if (opts.tests_at && *opts.tests_at == rec.step) tests_at_object = results.dump(2) + "\n";
      for (std::size_t t = 0; t < ids.size(); ++t) extend(test_runs[t], rec.step, rec.results[t]);
    }
  };
  if (auto ok = replay(*spec, *trace, *mon, after); !ok) return report(ok.error());

  if (format == "r2u2") {
    for (std::size_t f = 0; f < spec->formulas.size(); ++f)
      if (r2u2_has[f])
        out += fmt::format("{}:{},{}\n", spec->formulas[f].label, r2u2_open[f].to,
                           r2u2_letter(r2u2_open[f].value));
  } else if (format == "text") {
    out += fmt::format("{}: {} steps, {} formulas, {} actionpoints, {} tests\n", opts.trace,
                       trace->step_count(), spec->formulas.size(), spec->actionpoints.size(),
                       ids.size());
    for (std::size_t f = 0; f < spec->formulas.size(); ++f) {
      out += fmt::format("\nformula {} ({}, horizon {} steps)\n", spec->formulas[f].label,
                         spec->formulas[f].past_section ? "PTSPEC" : "FTSPEC", mon->horizon(f));
      print_runs(out, formula_runs[f], [](Truth t) { return std::string(to_string(t)); });
    }
    for (std::size_t a = 0; a < spec->actionpoints.size(); ++a) {
      out += fmt::format("\nactionpoint {} (persist {})\n", spec->actionpoints[a].name,
                         spec->actionpoints[a].persist);
      print_runs(out, action_runs[a], [](LcState s) { return std::string(to_string(s)); });
    }
    for (std::size_t t = 0; t < ids.size(); ++t) {
      bool all_unknown = true;
      for (const auto& r : test_runs[t])
        all_unknown = all_unknown && r.value == TestResult::unknown;
      if (model && all_unknown) continue;  // unbound model tests: listed in the summary only
      out += fmt::format("\ntest {}\n", ids[t]);
      print_runs(out, test_runs[t], [](TestResult r) { return std::string(to_string(r)); });
    }
    if (model) {
      std::size_t unknown_tests = 0;
      for (std::size_t t = 0; t < ids.size(); ++t) {
        bool all_unknown = true;
        for (const auto& r : test_runs[t])
          all_unknown = all_unknown && r.value == TestResult::unknown;
        unknown_tests += all_unknown;
      }
      out += fmt::format(
          "\n{} other model tests are UNKNOWN throughout (not bound or never "
          "enabled)\n",
          unknown_tests);
    }
  }
  if (!opts.tests_out.empty()) {
    const std::string& content = opts.tests_at ? *tests_at_object : tests_out;
    if (int rc = write_output(opts.tests_out, content); rc != 0) return rc;
  }
  return write_output(opts.output, out);
}

const bool kRegistered = register_command(
    "monitor", "Run limit checks and temporal-logic monitors over a trace (test results)",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("--spec", opts->spec,
                     "monitor spec (C2PO subset, docs/formats/monitor-spec.md)");
      cmd.add_option("--trace", opts->trace, "trace CSV (docs/formats/trace-csv.md)");
      cmd.add_option("--model", opts->model,
                     "FML model (YAML) or compiled model (JSON): validate bindings, report every "
                     "model test per step");
      cmd.add_flag("--json", opts->json, "JSON lines (docs/formats/verdicts.md); = --format json");
      cmd.add_option("--format", opts->format, "text (default), json or r2u2");
      cmd.add_option("-o,--output", opts->output, "write to this file instead of stdout");
      cmd.add_option("--tests-out", opts->tests_out,
                     "write the per-step test results (JSON lines) to this file");
      cmd.add_option("--tests-at", opts->tests_at,
                     "with --tests-out: write only this step's results, as the JSON object "
                     "`haven diagnose --tests` reads");
      CLI::App* check = cmd.add_subcommand("check", "Parse and check a monitor spec");
      check->add_option("spec", opts->check_spec, "monitor spec")->required();
      check->add_option("--model", opts->model, "also check the test bindings against a model");
      check->add_option("-o,--output", opts->output, "write to this file instead of stdout");
      cmd.callback([&action, opts] { action = [opts] { return run(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
