// bench-depends: monitor fml core
// Monitor throughput in formula-steps per second: 1, 10 and 100 random formulas of depth 1-5
// with intervals up to 1,000 steps, over a 1,000,000-step trace; and the engine memory per
// formula (docs/performance/monitor.md). Deterministic: fixed seeds. Two paths over the same
// rows: step() a row at a time (BM_MonitorTrace1M*, the live path) and step_block() over 256
// rows at a time (BM_MonitorTrace1MBlock*, recorded traces); both over the same rows, generated
// once before the timed loops.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"

// Every allocation of the program is counted, so that the benchmark can report allocations per
// step (the engine promises none once warm).
namespace {
long g_allocations = 0;
}  // namespace
// Not inlined: g++ 12 would otherwise see free() applied to what `operator new` returned
// (-Wmismatched-new-delete), although both are these malloc-based replacements.
[[gnu::noinline]] void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n != 0 ? n : 1)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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

// With `bind`, every formula is also bound to a test (`TESTS t.f<i>: f<i>;`), so that each step
// also produces test records.
Monitor make_monitor(int formulas, int depth, bool bind = false) {
  std::mt19937 rng(20261213u + static_cast<unsigned>(formulas * 10 + depth));
  std::string text = "INPUT p0, p1, p2, p3: bool;\nFTSPEC\n";
  for (int f = 0; f < formulas; ++f)
    text += "  f" + std::to_string(f) + ": " + formula(rng, depth) + ";\n";
  if (bind) {
    text += "TESTS\n";
    for (int f = 0; f < formulas; ++f)
      text += "  t.f" + std::to_string(f) + ": f" + std::to_string(f) + ";\n";
  }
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

// Rows per Monitor::step_block call in the batch benchmarks: the engine's own block (kBlock in
// monitor.cpp, 256 steps since round 11; 64 before).
constexpr std::size_t kBlockRows = 256;

// The trace: kTraceSteps rows of kInputs samples, generated once (a recorded trace is data in
// memory, so the timed loop measures the monitor, not the generator). Each input stays put most
// of the time (a recorded trace changes slowly), flipping with probability 1/8 per step.
constexpr std::int64_t kTraceSteps = 1'000'000;
const std::vector<Sample>& trace() {
  static const std::vector<Sample> rows = [] {
    std::vector<Sample> out(static_cast<std::size_t>(kTraceSteps) * kInputs);
    Bits bits;
    std::vector<Sample> row(kInputs);
    for (std::int64_t s = 0; s < kTraceSteps; ++s) {
      const std::uint64_t r = bits.next();
      for (int j = 0; j < kInputs; ++j)
        if (((r >> (4 * j)) & 7u) == 0) row[j].value = row[j].value != 0 ? 0 : 1;
      for (auto& x : row) x.status = Status::ok;
      std::copy(row.begin(), row.end(), out.begin() + static_cast<std::ptrdiff_t>(s * kInputs));
    }
    return out;
  }();
  return rows;
}

// `block` = 0: one step() per row (the live path); else step_block() over `block` rows at a
// time. Either way over the same pre-generated rows (BM_MonitorStep cycles through them).
void run_steps(benchmark::State& state, bool one_million, bool bind = false,
               std::size_t block = 0) {
  const int formulas = static_cast<int>(state.range(0));
  const int depth = static_cast<int>(state.range(1));
  Monitor mon = make_monitor(formulas, depth, bind);
  const std::vector<Sample>& rows = trace();
  std::size_t records = 0;
  std::int64_t steps = 0;
  std::size_t verdicts = 0;
  const std::int64_t per_iteration = one_million ? kTraceSteps : 1;
  const long allocations_before = g_allocations;
  auto take = [&] {
    verdicts += mon.verdicts().size();
    records += mon.test_records().size();
  };
  auto row = [&](std::int64_t s, std::size_t n) {
    return std::span<const Sample>(
        rows.data() + static_cast<std::size_t>(s % kTraceSteps) * kInputs, n * kInputs);
  };
  for (auto _ : state) {
    if (block == 0) {
      for (std::int64_t s = 0; s < per_iteration; ++s) {
        mon.step(row(steps + s, 1));
        take();
      }
    } else {
      for (std::int64_t s = 0; s < per_iteration; s += static_cast<std::int64_t>(block)) {
        const auto n = static_cast<std::size_t>(
            std::min<std::int64_t>(static_cast<std::int64_t>(block), per_iteration - s));
        mon.step_block(row(steps + s, n), n);
        take();
      }
    }
    steps += per_iteration;
  }
  const long allocations = g_allocations - allocations_before;
  std::size_t bytes = 0;
  for (int f = 0; f < formulas; ++f) bytes += mon.formula_memory_bytes(static_cast<std::size_t>(f));
  state.counters["formula_steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps) * formulas, benchmark::Counter::kIsRate);
  state.counters["bytes_per_formula"] = static_cast<double>(bytes) / formulas;
  state.counters["verdicts"] = static_cast<double>(verdicts);
  state.counters["records"] = static_cast<double>(records);
  // Includes the warm-up (the first steps size the queues of the test bindings).
  state.counters["allocs_per_step"] = static_cast<double>(allocations) / static_cast<double>(steps);
}

void BM_MonitorStep(benchmark::State& state) { run_steps(state, false); }
void BM_MonitorTrace1M(benchmark::State& state) { run_steps(state, true); }
void BM_MonitorTrace1MBoundTests(benchmark::State& state) { run_steps(state, true, true); }
void BM_MonitorTrace1MBlock(benchmark::State& state) { run_steps(state, true, false, kBlockRows); }
void BM_MonitorTrace1MBlockBoundTests(benchmark::State& state) {
  run_steps(state, true, true, kBlockRows);
}

// Each 1,000,000-step configuration runs once: the trace is the repetition.
void once(benchmark::internal::Benchmark* b) { b->Iterations(1)->Unit(benchmark::kMillisecond); }
const std::vector<std::vector<std::int64_t>> kAll = {{1, 10, 100}, {1, 3, 5}};
const std::vector<std::vector<std::int64_t>> kBound = {{1, 10}, {1, 3}};

BENCHMARK(BM_MonitorStep)->ArgsProduct({{1, 10, 100}, {1, 2, 3, 4, 5}});
BENCHMARK(BM_MonitorTrace1M)->ArgsProduct(kAll)->Apply(once);
// The same with every formula bound to a test: verdicts become test records each step.
BENCHMARK(BM_MonitorTrace1MBoundTests)->ArgsProduct(kBound)->Apply(once);
// The batch path: the same traces through step_block().
BENCHMARK(BM_MonitorTrace1MBlock)->ArgsProduct(kAll)->Apply(once);
BENCHMARK(BM_MonitorTrace1MBlockBoundTests)->ArgsProduct(kBound)->Apply(once);

}  // namespace
