// `haven diagnose`: the Diagnostic Reasoner on files (docs/cli/diagnose.md).
#include <algorithm>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "apps/haven/command.hpp"
#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"
#include "haven/diagnosis/json.hpp"
#include "haven/diagnosis/reasoner.hpp"
#include "haven/diagnosis/results.hpp"
#include "haven/fml/load.hpp"

namespace haven::app {
namespace {

using diagnosis::Diagnosis;
using diagnosis::Label;

struct Options {
  std::string model;
  std::string mode;
  std::string tests;
  std::vector<std::string> active;
  bool json = false;
  std::string output = "-";
  std::size_t max_cardinality = 3;
  std::size_t max_diagnoses = 100;
  std::size_t node_budget = 100'000;
};

std::string fault_list(const fml::CompiledModel& model, const std::vector<std::size_t>& faults) {
  std::vector<std::string> ids;
  for (std::size_t f : faults) ids.push_back(model.faults[f].id);
  return fmt::format("{{{}}}", fmt::join(ids, ", "));
}

std::string human_report(const Diagnosis& d, const fml::CompiledModel& model) {
  std::string out;
  auto line = [&out](const std::string& s) { out += s + "\n"; };
  std::size_t known = 0, failed = 0;
  for (auto r : d.effective_results) {
    known += r != diagnosis::TestResult::unknown;
    failed += r == diagnosis::TestResult::fail;
  }
  std::vector<std::string> running;
  for (const auto& ref : d.active_procedures)
    running.push_back(model.refinements[ref.refinement].procedures[ref.procedure].id);
  line(fmt::format(
      "{}, mode {}: {} of {} tests known ({} failed); procedures running: {}", model.system,
      model.modes[d.mode], known, d.effective_results.size(), failed,
      running.empty() ? std::string("none") : fmt::format("{}", fmt::join(running, ", "))));
  line("");
  line("Faults");
  std::size_t width = 0;
  for (const auto& f : model.faults) width = std::max(width, f.id.size());
  for (Label label : {Label::bad, Label::suspect, Label::good, Label::unknown}) {
    std::vector<std::size_t> faults;
    for (std::size_t f = 0; f < d.faults.size(); ++f)
      if (d.faults[f].label == label) faults.push_back(f);
    std::sort(faults.begin(), faults.end(), [&](std::size_t a, std::size_t b) {
      return model.faults[a].id < model.faults[b].id;
    });
    for (std::size_t f : faults) {
      const auto& h = d.faults[f];
      std::vector<std::string> flags;
      if (h.single_fault_candidate) flags.emplace_back("single-fault candidate");
      if (h.in_minimal_diagnosis) flags.emplace_back("in a minimal diagnosis");
      if (h.redundant) flags.emplace_back("redundant");
      std::string row =
          fmt::format("  {:<8} {:<{}}", diagnosis::to_string(label), model.faults[f].id, width);
      if (!flags.empty()) row += fmt::format("  {}", fmt::join(flags, ", "));
      while (!row.empty() && row.back() == ' ') row.pop_back();
      line(row);
    }
  }
  line("");
  line("Ambiguity groups");
  if (d.groups.empty()) line("  none");
  for (std::size_t g = 0; g < d.groups.size(); ++g) {
    const auto& group = d.groups[g];
    line(fmt::format("  {}. {}  H = {:.3f} bits", g + 1, fault_list(model, group.faults),
                     group.entropy_bits));
    if (group.procedures.empty() && group.faults.size() > 1)
      line("     no procedure of the model can split it");
    for (const auto& p : group.procedures) {
      std::vector<std::string> parts;
      for (const auto& o : p.outcomes) parts.push_back(fault_list(model, o));
      line(fmt::format(
          "     {}: gain {:.3f} bits, cost {}, score {:.3f} -> {}",
          model.refinements[p.procedure.refinement].procedures[p.procedure.procedure].id,
          p.information_gain_bits, p.cost, p.score, fmt::join(parts, " | ")));
    }
  }
  line("");
  line(fmt::format("Minimal diagnoses ({}, {} listed, cardinality <= {}, {} search nodes)",
                   d.diagnoses_status == diagnosis::EnumerationStatus::complete
                       ? "complete"
                       : "cut by the budget",
                   d.diagnoses.size(), d.limits.max_cardinality, d.diagnosis_nodes));
  if (d.diagnoses.empty()) line("  none");
  for (std::size_t i = 0; i < d.diagnoses.size(); ++i)
    line(fmt::format("  {}. {}  p = {:.3f}", i + 1, fault_list(model, d.diagnoses[i].faults),
                     d.diagnoses[i].probability));
  line("");
  line("Inconsistent tests (failed, nothing left to explain them)");
  if (d.inconsistent_tests.empty()) line("  none");
  for (std::size_t t : d.inconsistent_tests) line("  " + model.tests[t].id);
  line("");
  if (const auto rec = diagnosis::recommended_procedure(d)) {
    const auto& p = rec->procedure;
    line(fmt::format("Recommended procedure: {} (splits group {}, {:.3f} bits per unit cost)",
                     model.refinements[p.procedure.refinement].procedures[p.procedure.procedure].id,
                     rec->group + 1, p.score));
  } else {
    line("Recommended procedure: none");
  }
  return out;
}

int run(const Options& opts) {
  auto model = fml::load_compiled_model(opts.model);
  if (!model) return report(model.error());

  diagnosis::DiagnosisInput input;
  input.mode = model->mode_index(opts.mode);
  if (input.mode == fml::kNone) {
    const std::string hint = core::did_you_mean(opts.mode, model->modes);
    return report(
        core::Error{core::ErrorKind::usage,
                    fmt::format("unknown mode '{}' (modes: {}){}", opts.mode,
                                fmt::join(model->modes, ", "), hint.empty() ? "" : " — " + hint),
                    {}});
  }
  std::vector<std::string> procedure_ids;
  for (const auto& r : model->refinements)
    for (const auto& p : r.procedures) procedure_ids.push_back(p.id);
  for (const std::string& id : opts.active) {
    bool found = false;
    for (std::size_t r = 0; r < model->refinements.size(); ++r)
      for (std::size_t p = 0; p < model->refinements[r].procedures.size(); ++p)
        if (model->refinements[r].procedures[p].id == id) {
          input.active_procedures.push_back({r, p});
          found = true;
        }
    if (!found) {
      const std::string hint = core::did_you_mean(id, procedure_ids);
      return report(
          core::Error{core::ErrorKind::usage,
                      fmt::format("unknown procedure '{}'{}", id, hint.empty() ? "" : " — " + hint),
                      {}});
    }
  }

  auto text = core::read_text_file(opts.tests);
  if (!text) return report(text.error());
  auto entries = diagnosis::parse_results(*text, opts.tests);
  if (!entries) return report(entries.error());
  auto observations = diagnosis::resolve_results(*entries, *model);
  if (!observations) return report(observations.error());
  input.observations = std::move(*observations);
  // The diagnosis is as of the newest result: deterministic, no clock.
  for (const auto& e : *entries)
    if (e.t_s) input.t_s = std::max(input.t_s, *e.t_s);

  if (auto ok = diagnosis::check_input(*model, input); !ok) return report(ok.error());
  diagnosis::DiagnosisLimits limits;
  limits.max_cardinality = opts.max_cardinality;
  limits.max_diagnoses = opts.max_diagnoses;
  limits.node_budget = opts.node_budget;
  const Diagnosis d = diagnosis::diagnose(*model, input, limits);
  return write_output(opts.output,
                      opts.json ? diagnosis::to_json(d, *model) : human_report(d, *model));
}

const bool kRegistered = register_command(
    "diagnose", "Diagnose faults from test results (D-matrix reasoner)",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("--model", opts->model, "FML model (YAML) or compiled model (JSON)")
          ->required();
      cmd.add_option("--mode", opts->mode, "current mode of the aircraft")->required();
      cmd.add_option(
             "--tests", opts->tests,
             "test results: JSON {\"test\": \"PASS\"|\"FAIL\"|\"UNKNOWN\"} or CSV test,result")
          ->required();
      cmd.add_option("--active", opts->active, "a refinement procedure running now (repeatable)");
      cmd.add_flag("--json", opts->json,
                   "print the diagnosis as JSON (docs/formats/diagnosis-json.md)");
      cmd.add_option("-o,--output", opts->output, "write to this file instead of stdout");
      cmd.add_option("--max-cardinality", opts->max_cardinality,
                     "largest minimal diagnosis enumerated (default 3)");
      cmd.add_option("--max-diagnoses", opts->max_diagnoses,
                     "most minimal diagnoses listed (default 100)");
      cmd.add_option("--node-budget", opts->node_budget,
                     "search nodes for the minimal diagnoses (default 100000)");
      cmd.callback([&action, opts] { action = [opts] { return run(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
