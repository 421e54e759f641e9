// bench-depends: monitor fml core
// Monitor throughput in formula-steps per second: 1, 10 and 100 random formulas of depth 1-5
// with intervals up to 1,000 steps, over a 1,000,000-step trace; and the engine memory per
// formula (docs/performance/monitor.md). Deterministic: fixed seeds.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"

namespace {

using haven::monitor::Monitor;
using haven::monitor::Sample;
using haven::monitor::Status;

constexpr int kInputs = 4;

std::string interval(std::mt19937& rng) {
  std::uniform_int_distribution<int> hi(0, 1000);
  const int b = hi(rng);
  const int a = std::uniform_int_distribution<int>(0, b)(rng);
  return "[" + std::to_string(a) + "," + std::to_string(b) + "]";
}

// A formula whose longest path has exactly `depth` operators above the atoms.
std::string formula(std::mt19937& rng, int depth) {
  auto atom = [&] {
    return "p" + std::to_string(std::uniform_int_distribution<int>(0, kInputs - 1)(rng));
  };
  if (depth == 0) return atom();
  static const char* kUnary[] = {"G", "F", "H", "O", "!"};
  static const char* kBinary[] = {"U", "R", "S", "T", "&&", "||", "->"};
  const int pick = std::uniform_int_distribution<int>(0, 11)(rng);
  if (pick < 5) {
    std::string op = kUnary[pick];
    if (op != "!") op += interval(rng);
    return op + " (" + formula(rng, depth - 1) + ")";
  }
  std::string op = kBinary[pick - 5];
  if (op.size() == 1) op += interval(rng);
  const int other = std::uniform_int_distribution<int>(0, depth - 1)(rng);
  return "(" + formula(rng, depth - 1) + ") " + op + " (" + formula(rng, other) + ")";
}

Monitor make_monitor(int formulas, int depth) {
  std::mt19937 rng(20261213u + static_cast<unsigned>(formulas * 10 + depth));
  std::string text = "INPUT p0, p1, p2, p3: bool;\nFTSPEC\n";
  for (int f = 0; f < formulas; ++f) text += "  " + formula(rng, depth) + ";\n";
  auto spec = haven::monitor::parse_spec(text, "bench.c2po");
  if (!spec) std::abort();
  auto mon = Monitor::create(*spec);
  if (!mon) std::abort();
  return std::move(*mon);
}

// Random bits, cheap enough not to dominate: xorshift64.
struct Bits {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
};

void run_steps(benchmark::State& state, bool one_million) {
  const int formulas = static_cast<int>(state.range(0));
  const int depth = static_cast<int>(state.range(1));
  Monitor mon = make_monitor(formulas, depth);
  Bits bits;
  std::vector<Sample> row(kInputs);
  std::int64_t steps = 0;
  std::size_t verdicts = 0;
  const std::int64_t per_iteration = one_million ? 1'000'000 : 1;
  for (auto _ : state) {
    for (std::int64_t s = 0; s < per_iteration; ++s) {
      // Each input stays put most of the time (a recorded trace changes slowly), flipping with
      // probability 1/8.
      const std::uint64_t r = bits.next();
      for (int j = 0; j < kInputs; ++j)
        if (((r >> (4 * j)) & 7u) == 0) row[j].value = row[j].value != 0 ? 0 : 1;
      for (auto& x : row) x.status = Status::ok;
      mon.step(row);
      verdicts += mon.verdicts().size();
    }
    steps += per_iteration;
  }
  benchmark::DoNotOptimize(verdicts);
  std::size_t bytes = 0;
  for (int f = 0; f < formulas; ++f) bytes += mon.formula_memory_bytes(static_cast<std::size_t>(f));
  state.counters["formula_steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps) * formulas, benchmark::Counter::kIsRate);
  state.counters["bytes_per_formula"] = static_cast<double>(bytes) / formulas;
  state.counters["verdicts"] = static_cast<double>(verdicts);
}

void BM_MonitorStep(benchmark::State& state) { run_steps(state, false); }
void BM_MonitorTrace1M(benchmark::State& state) { run_steps(state, true); }

BENCHMARK(BM_MonitorStep)->ArgsProduct({{1, 10, 100}, {1, 2, 3, 4, 5}});
BENCHMARK(BM_MonitorTrace1M)
    ->ArgsProduct({{1, 10, 100}, {1, 3, 5}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
