// bench-depends: diagnosis fml core
// The Diagnostic Reasoner against the AOS-DR two-pass loop (docs/performance/diagnosis.md).
// Inputs: random D-matrices of T tests × F faults with each cell 1 with probability `density`;
// results: a fraction `failed` of the tests FAIL, a fraction `pass` of the rest PASS (half by
// default), the others UNKNOWN (fixed seeds, so every run sees the same inputs). The extra rows
// with many failures and no passes are the AOS loop's hard case: many suspects, each implicated
// by several failed tests.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <tuple>

#include "aos_baseline.hpp"
#include <benchmark/benchmark.h>

#include "haven/diagnosis/reasoner.hpp"

namespace {

using haven::diagnosis::TestResult;

struct Problem {
  haven::fml::CompiledModel model;
  std::vector<TestResult> results;
  haven::bench::AosMatrix aos;
  std::vector<haven::bench::AosResult> aos_results;
};

const Problem& problem(int tests, int faults, int density_pct, int failed_pct, int pass_pct) {
  static std::map<std::tuple<int, int, int, int, int>, std::unique_ptr<Problem>> cache;
  auto& slot = cache[{tests, faults, density_pct, failed_pct, pass_pct}];
  if (slot) return *slot;
  slot = std::make_unique<Problem>();
  Problem& p = *slot;
  std::mt19937_64 rng(
      0x5eed0000u + static_cast<unsigned>(tests * 7 + faults * 13 + density_pct * 17 + failed_pct));
  std::uniform_real_distribution<double> u(0, 1);
  auto& m = p.model;
  m.system = "bench";
  m.modes = {"m"};
  for (int f = 0; f < faults; ++f)
    m.faults.push_back({"f" + std::to_string(f), haven::fml::kNone, {}});
  for (int t = 0; t < tests; ++t) m.tests.push_back({"t" + std::to_string(t)});
  haven::fml::ModeMatrix mm;
  mm.mode = "m";
  mm.observable.assign(static_cast<std::size_t>(tests), true);
  mm.cover.assign(static_cast<std::size_t>(tests),
                  haven::core::Bitset(static_cast<std::size_t>(faults)));
  p.aos.resize(static_cast<std::uint32_t>(faults), static_cast<std::uint32_t>(tests));
  for (int t = 0; t < tests; ++t)
    for (int f = 0; f < faults; ++f)
      if (u(rng) < density_pct / 100.0) {
        mm.cover[static_cast<std::size_t>(t)].set(static_cast<std::size_t>(f));
        p.aos.set(static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(t));
      }
  m.matrices.push_back(std::move(mm));
  for (int t = 0; t < tests; ++t) {
    const double x = u(rng);
    const TestResult r = x < failed_pct / 100.0 ? TestResult::fail
                         : x < failed_pct / 100.0 + (1 - failed_pct / 100.0) * pass_pct / 100.0
                             ? TestResult::pass
                             : TestResult::unknown;
    p.results.push_back(r);
    p.aos_results.push_back(r == TestResult::fail   ? haven::bench::AosResult::fail
                            : r == TestResult::pass ? haven::bench::AosResult::pass
                                                    : haven::bench::AosResult::unknown);
  }
  // The baseline must give the same labels, or the comparison means nothing.
  const auto labels = haven::diagnosis::compute_labels(m.matrices[0], m.faults.size(), p.results);
  std::vector<haven::bench::AosMode> modes;
  haven::bench::aos_process(p.aos, p.aos_results, modes);
  for (std::size_t f = 0; f < m.faults.size(); ++f) {
    const auto want = labels.bad.test(f)       ? haven::bench::AosMode::bad
                      : labels.suspect.test(f) ? haven::bench::AosMode::suspect
                      : labels.good.test(f)    ? haven::bench::AosMode::good
                                               : haven::bench::AosMode::unknown;
    if (modes[f] != want) {
      std::fprintf(stderr, "AOS baseline disagrees with the reasoner at fault %zu\n", f);
      std::abort();
    }
  }
  return p;
}

void args(benchmark::internal::Benchmark* b) {
  for (auto [t, f] : {std::pair{50, 50}, std::pair{100, 100}, std::pair{1000, 10000}})
    for (int density : {1, 10})
      for (int failed : {1, 10}) b->Args({t, f, density, failed, 50});
  for (auto [t, f] : {std::pair{50, 50}, std::pair{100, 100}}) b->Args({t, f, 10, 50, 0});
  b->ArgNames({"T", "F", "dens%", "fail%", "pass%"});
  b->Unit(benchmark::kMicrosecond);
}

const Problem& problem_of(const benchmark::State& s) {
  return problem(static_cast<int>(s.range(0)), static_cast<int>(s.range(1)),
                 static_cast<int>(s.range(2)), static_cast<int>(s.range(3)),
                 static_cast<int>(s.range(4)));
}

// Labels + single-fault candidates + inconsistent tests + ambiguity groups from the results,
// as the on-board loop runs it: a Diagnoser keeps its buffers between calls (like AOS's
// preallocated failure-mode array).
void BM_Full(benchmark::State& state) {
  const Problem& p = problem_of(state);
  haven::diagnosis::Diagnoser d(p.model);
  for (auto _ : state) {
    d.run(0, p.results);
    benchmark::DoNotOptimize(d.labels().bad.words());
    benchmark::DoNotOptimize(d.groups().members().data());
  }
  state.counters["groups"] = static_cast<double>(d.groups().size());
  state.counters["suspects"] = static_cast<double>(d.labels().suspect.count());
}
BENCHMARK(BM_Full)->Apply(args);

// The same without the AVX2 build of the small-model kernel (what a CPU without AVX2 gets).
void BM_FullPortable(benchmark::State& state) {
  const Problem& p = problem_of(state);
  haven::diagnosis::Diagnoser d(p.model, haven::diagnosis::Diagnoser::Kernel::portable);
  for (auto _ : state) {
    d.run(0, p.results);
    benchmark::DoNotOptimize(d.labels().bad.words());
    benchmark::DoNotOptimize(d.groups().members().data());
  }
}
BENCHMARK(BM_FullPortable)->Apply(args);

// The same through the value API (compute_labels + ambiguity_groups, fresh vectors each call).
void BM_FullValues(benchmark::State& state) {
  const Problem& p = problem_of(state);
  for (auto _ : state) {
    auto labels =
        haven::diagnosis::compute_labels(p.model.matrices[0], p.model.faults.size(), p.results);
    auto g = haven::diagnosis::ambiguity_groups(p.model, 0, labels, p.results);
    benchmark::DoNotOptimize(labels.bad.words());
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_FullValues)->Apply(args);

// Labels only (GOOD/BAD/SUSPECT/UNKNOWN + SF + inconsistent tests), buffers reused: the same
// output as the AOS loop computes, plus SF.
void BM_Labels(benchmark::State& state) {
  const Problem& p = problem_of(state);
  haven::diagnosis::LabelSets labels;
  std::vector<std::size_t> failed;
  for (auto _ : state) {
    haven::diagnosis::compute_labels(p.model.matrices[0], p.model.faults.size(), p.results, labels,
                                     failed);
    benchmark::DoNotOptimize(labels.bad.words());
  }
}
BENCHMARK(BM_Labels)->Apply(args);

// The AOS two-pass loop (labels only) on the same inputs.
void BM_Aos(benchmark::State& state) {
  const Problem& p = problem_of(state);
  std::vector<haven::bench::AosMode> modes;
  for (auto _ : state) {
    haven::bench::aos_process(p.aos, p.aos_results, modes);
    benchmark::DoNotOptimize(modes.data());
  }
}
BENCHMARK(BM_Aos)->Apply(args);

// One test changes its result (cycling PASS → FAIL → UNKNOWN over the tests): the Reasoner's
// incremental update of labels, single-fault candidates and inconsistent tests.
void BM_Update(benchmark::State& state) {
  const Problem& p = problem_of(state);
  haven::diagnosis::Reasoner r(p.model);
  for (std::size_t t = 0; t < p.results.size(); ++t) r.set_result(t, {p.results[t], 0});
  std::size_t t = 0;
  int k = 0;
  for (auto _ : state) {
    const TestResult next = k % 3 == 0   ? TestResult::fail
                            : k % 3 == 1 ? TestResult::pass
                                         : p.results[t];
    r.set_result(t, {next, 0});
    benchmark::DoNotOptimize(r.labels().bad.words());
    if (k % 3 == 2) t = (t + 1) % p.results.size();
    ++k;
  }
}
BENCHMARK(BM_Update)->Apply(args);

// Minimal diagnoses with the default limits (cardinality ≤ 3, ≤ 100, 100,000 nodes).
void BM_MinimalDiagnoses(benchmark::State& state) {
  const Problem& p = problem_of(state);
  const auto labels =
      haven::diagnosis::compute_labels(p.model.matrices[0], p.model.faults.size(), p.results);
  const auto priors = haven::diagnosis::fault_priors(p.model);
  haven::diagnosis::DiagnosesResult last;
  for (auto _ : state) {
    last = haven::diagnosis::minimal_diagnoses(p.model.matrices[0], labels, p.results, priors, {});
    benchmark::DoNotOptimize(last.diagnoses.data());
  }
  state.counters["diagnoses"] = static_cast<double>(last.diagnoses.size());
  state.counters["nodes"] = static_cast<double>(last.nodes);
  state.counters["complete"] = last.status == haven::diagnosis::EnumerationStatus::complete ? 1 : 0;
}
BENCHMARK(BM_MinimalDiagnoses)->Apply(args);

// Minimal hitting sets of `parts` independent 4-cycles ({a,b},{b,c},{c,d},{d,a} over four
// faults of their own; each needs two faults, two ways): 2^parts minimal diagnoses of
// 2·parts faults, cap = 2·parts. Split into connected parts (1) or searched as one (0).
void BM_HittingSetsByParts(benchmark::State& state) {
  const auto parts = static_cast<std::size_t>(state.range(0));
  const bool split = state.range(1) != 0;
  const std::size_t faults = 4 * parts;
  std::vector<haven::core::Bitset> conflicts;
  for (std::size_t p = 0; p < parts; ++p)
    for (std::size_t i = 0; i < 4; ++i) {
      haven::core::Bitset c(faults);
      c.set(4 * p + i);
      c.set(4 * p + (i + 1) % 4);
      conflicts.push_back(c);
    }
  const std::vector<double> priors(faults, 0.01);
  haven::diagnosis::DiagnosisLimits limits;
  limits.max_cardinality = 2 * parts;
  limits.max_diagnoses = 1000;
  haven::diagnosis::DiagnosesResult last;
  for (auto _ : state) {
    last = haven::diagnosis::minimal_hitting_sets(conflicts, priors, limits, split);
    benchmark::DoNotOptimize(last.diagnoses.data());
  }
  state.counters["diagnoses"] = static_cast<double>(last.diagnoses.size());
  state.counters["nodes"] = static_cast<double>(last.nodes);
  state.counters["complete"] = last.status == haven::diagnosis::EnumerationStatus::complete ? 1 : 0;
}
BENCHMARK(BM_HittingSetsByParts)
    ->ArgsProduct({{2, 4, 6}, {0, 1}})
    ->ArgNames({"parts", "split"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
