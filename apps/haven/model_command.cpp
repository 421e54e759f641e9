// `haven model …`: check, compile, graph, dmatrix and summary of an FML model (docs/cli/model.md).
#include <cstdio>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apps/haven/command.hpp"
#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"
#include "haven/fml/compiled_json.hpp"
#include "haven/fml/export.hpp"
#include "haven/fml/load.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string file;
  std::string output;
  std::string dmatrix_dir;
  std::string view = "system";
  std::string mode;
  std::string format = "text";
  bool verbose = false;
  bool quiet = false;
};

// Loads and compiles; prints warnings to stderr. On failure, reports and returns the exit code.
std::optional<fml::Compilation> load(const Options& o, int& exit_code) {
  core::Diagnostics warnings;
  auto compiled = fml::load_model_file(o.file, &warnings);
  if (!compiled) {
    exit_code = report(compiled.error());
    return std::nullopt;
  }
  if (!o.quiet && !warnings.empty()) fmt::print(stderr, "{}", warnings.format_all());
  exit_code = 0;
  return std::move(*compiled);
}

int run_check(const Options& o) {
  // A compiled document is checked by reading it back (format, version, every index).
  if (auto text = core::read_text_file(o.file); text && fml::looks_like_compiled_json(*text)) {
    auto m = fml::compiled_model_from_json(*text, o.file);
    if (!m) return report(m.error());
    fmt::print("{}: valid compiled model: {} components, {} faults, {} tests, {} modes\n", o.file,
               m->components.size(), m->faults.size(), m->tests.size(), m->modes.size());
    return 0;
  }
  int code = 0;
  auto c = load(o, code);
  if (!c) return code;
  fmt::print("{}: valid: {} components, {} faults, {} tests, {} modes\n", o.file,
             c->model.components.size(), c->model.faults.size(), c->model.tests.size(),
             c->model.modes.size());
  if (o.verbose) fmt::print("{}", fml::model_summary(*c));
  return 0;
}

int run_summary(const Options& o) {
  int code = 0;
  auto c = load(o, code);
  if (!c) return code;
  fmt::print("{}", fml::model_summary(*c));
  return 0;
}

int run_compile(const Options& o) {
  int code = 0;
  auto c = load(o, code);
  if (!c) return code;
  // Everything is computed before anything is written, and what this run wrote is removed if a
  // later write fails: no partial set of outputs.
  std::vector<std::pair<std::filesystem::path, std::string>> outputs;
  outputs.emplace_back(o.output, fml::to_json(c->model));
  if (!o.dmatrix_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.dmatrix_dir, ec);
    if (ec) {
      return report(
          core::Error{core::ErrorKind::unreadable,
                      fmt::format("{}: cannot create folder: {}", o.dmatrix_dir, ec.message()),
                      {}});
    }
    for (std::size_t m = 0; m < c->model.modes.size(); ++m)
      outputs.emplace_back(std::filesystem::path(o.dmatrix_dir) / (c->model.modes[m] + ".csv"),
                           fml::dmatrix_csv(c->model, m));
  }
  std::vector<std::filesystem::path> written;
  for (const auto& [path, content] : outputs) {
    if (path == "-") {
      std::fwrite(content.data(), 1, content.size(), stdout);
      continue;
    }
    auto ok = core::write_file_atomically(path, content);
    if (!ok) {
      for (const auto& p : written) std::filesystem::remove(p);
      return report(ok.error());
    }
    written.push_back(path);
  }
  return 0;
}

int run_graph(const Options& o) {
  int code = 0;
  auto c = load(o, code);
  if (!c) return code;
  const std::string dot = o.view == "system" ? fml::dot_system(*c) : fml::dot_functions(c->model);
  return write_output(o.output, dot);
}

int run_dmatrix(const Options& o) {
  int code = 0;
  auto c = load(o, code);
  if (!c) return code;
  const std::size_t mode = c->model.mode_index(o.mode);
  if (mode == fml::kNone) {
    return report(core::Error{core::ErrorKind::usage,
                              fmt::format("unknown mode '{}' (the model's modes: {}){}", o.mode,
                                          fmt::join(c->model.modes, ", "),
                                          [&] {
                                            auto hint = core::did_you_mean(o.mode, c->model.modes);
                                            return hint.empty() ? std::string() : ": " + hint;
                                          }()),
                              {}});
  }
  const std::string out =
      o.format == "csv" ? fml::dmatrix_csv(c->model, mode) : fml::dmatrix_text(c->model, mode);
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
}

void add_file(CLI::App& cmd, Options& o) {
  cmd.add_option("FILE", o.file, "FML model (.fml.yaml; included files are read too)")->required();
  cmd.add_flag("-q,--quiet", o.quiet, "do not print warnings");
}

const bool kRegistered = register_command(
    "model", "Check, compile and export FML fault models", [](CLI::App& model, Action& action) {
      model.require_subcommand(1);
      auto o = std::make_shared<Options>();

      CLI::App* check = model.add_subcommand(
          "check", "Validate a model: exit 0 valid, 1 invalid (with every problem), 2 unreadable");
      add_file(*check, *o);
      check->add_flag("-v,--verbose", o->verbose,
                      "also print the summary (counts, D-matrix shapes, ambiguity groups)");
      check->callback([&action, o] { action = [o] { return run_check(*o); }; });

      CLI::App* summary = model.add_subcommand(
          "summary", "Print counts, modes, D-matrix shapes and ambiguity groups");
      add_file(*summary, *o);
      summary->callback([&action, o] { action = [o] { return run_summary(*o); }; });

      CLI::App* compile =
          model.add_subcommand("compile", "Compile to the JSON document the on-board parts load");
      add_file(*compile, *o);
      compile->add_option("-o,--output", o->output, "compiled model (JSON); '-' for stdout")
          ->required();
      compile->add_option("--dmatrix-dir", o->dmatrix_dir,
                          "also write the D-matrix of each mode as DIR/<mode>.csv");
      compile->callback([&action, o] { action = [o] { return run_compile(*o); }; });

      CLI::App* graph = model.add_subcommand("graph", "Write a DOT view of the model");
      add_file(*graph, *o);
      graph
          ->add_option("--view", o->view,
                       "system (components, ports, wires, propagation) or "
                       "functions (the AND/OR tree)")
          ->check(CLI::IsMember({"system", "functions"}));
      graph->add_option("-o,--output", o->output, "DOT file; '-' for stdout")->required();
      graph->callback([&action, o] { action = [o] { return run_graph(*o); }; });

      CLI::App* dmatrix =
          model.add_subcommand("dmatrix", "Print the D-matrix of one mode on standard output");
      add_file(*dmatrix, *o);
      dmatrix->add_option("--mode", o->mode, "mode whose matrix to print")->required();
      dmatrix->add_option("--format", o->format, "text (a table for people) or csv")
          ->check(CLI::IsMember({"text", "csv"}));
      dmatrix->callback([&action, o] { action = [o] { return run_dmatrix(*o); }; });
    });

}  // namespace
}  // namespace haven::app
