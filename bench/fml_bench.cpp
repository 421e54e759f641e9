// bench-depends: fml core
// Compiling synthetic FML models of 100, 1,000 and 10,000 components: 10 faults, 2 anomalies,
// 1 test, an in and an out port per component; a chain of wires plus a skip wire every 7th
// component; a function tree of one leaf per component under groups of ten; 3 modes whose edge
// sets all differ (so each mode is propagated, none is shared). Two measurements: the compiler
// alone (ModelDecl → CompiledModel) and the whole load (YAML text → CompiledModel). Peak RSS of
// the process (getrusage) is reported as a counter; run one size per process to read it per
// size (docs/performance/fml.md gives the commands).
#include <string>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>

#include "haven/fml/compile.hpp"
#include "haven/fml/load.hpp"
#include "haven/fml/parse.hpp"

namespace {

std::string synthetic_model(int components) {
  std::string s = "fml: 1\nsystem: synthetic\nmodes: [m0, m1, m2]\n";
  s += "variables: {alt_agl_m: {unit: m, min: 0, max: 120}}\ncomponents:\n";
  for (int k = 0; k < components; ++k) {
    s += fmt::format(
        "  - id: c{0}\n"
        "    ports: {{in: [i], out: [o]}}\n"
        "    faults: [{{id: f0, prior: 1.0e-4}}, f1, f2, f3, f4, f5, f6, f7, f8, f9]\n"
        "    anomalies:\n"
        "      - {{id: a, causes: [f0, f1, f2, f3, f4], delay_s: [0, 1]}}\n"
        "      - {{id: b, causes: [f5, f6, f7, f8, f9, {{ref: in.i, modes: [m0]}}]}}\n"
        "    outputs: [{{port: o, causes: [a]}}]\n"
        "    tests: [{{id: t, causes: [a, b], delay_s: [0.5, 2]}}]\n",
        k);
  }
  s += "connections:\n";
  for (int k = 0; k + 1 < components; ++k) {
    s += fmt::format("  - {{from: c{}.o, to: c{}.i, modes: [m0, m1]}}\n", k, k + 1);
    if (k % 7 == 0 && k + 5 < components)
      s += fmt::format("  - {{from: c{}.o, to: c{}.i}}\n", k, k + 5);
  }
  s += "functions:\n";
  const int groups = (components + 9) / 10;
  std::string group_ids;
  for (int g = 0; g < groups; ++g) group_ids += fmt::format("{}g{}", g ? ", " : "", g);
  s += fmt::format("  - {{id: root, all: [{}]}}\n", group_ids);
  for (int g = 0; g < groups; ++g) {
    std::string leaves;
    for (int k = g * 10; k < std::min(components, g * 10 + 10); ++k)
      leaves += fmt::format("{}l{}", k == g * 10 ? "" : ", ", k);
    s += fmt::format("  - {{id: g{}, {}: [{}]}}\n", g, g % 2 ? "any" : "all", leaves);
  }
  for (int k = 0; k < components; ++k)
    s += fmt::format("  - {{id: l{0}, implemented_by: [c{0}]}}\n", k);
  s += "impacts:\n  - {faults: [c0.f0], restrict: {alt_agl_m: {min: 10}}}\n";
  return s;
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void BM_Compile(benchmark::State& state) {
  const std::string text = synthetic_model(static_cast<int>(state.range(0)));
  haven::core::Diagnostics d;
  auto decl = haven::fml::parse_model(text, "synthetic.fml.yaml", d, {});
  if (!decl || d.has_errors()) {
    state.SkipWithError("synthetic model does not parse");
    return;
  }
  std::size_t faults = 0, windows = 0;
  for (auto _ : state) {
    haven::core::Diagnostics diagnostics;
    auto compiled = haven::fml::compile(*decl, diagnostics);
    if (!compiled) {
      state.SkipWithError("synthetic model does not compile");
      return;
    }
    faults = compiled->model.faults.size();
    windows = 0;
    for (const auto& m : compiled->model.matrices) windows += m.windows.size();
    benchmark::DoNotOptimize(compiled->model.matrices.data());
  }
  state.counters["faults"] = static_cast<double>(faults);
  state.counters["windows"] = static_cast<double>(windows);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_LoadAndCompile(benchmark::State& state) {
  const std::string text = synthetic_model(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto compiled = haven::fml::load_model_text(text, "synthetic.fml.yaml", nullptr, {});
    if (!compiled) {
      state.SkipWithError("synthetic model does not load");
      return;
    }
    benchmark::DoNotOptimize(compiled->model.matrices.data());
  }
  state.counters["yaml_MiB"] = static_cast<double>(text.size()) / (1024.0 * 1024.0);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

}  // namespace

BENCHMARK(BM_Compile)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadAndCompile)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
