// bench-depends: loop sim runtime validation planning routing prognostics world io diagnosis
// monitor fml core The closed loop's cost (docs/performance/loop.md):
//   Fly: the S1000 case study (examples/s1000/scenario.yaml) flown end to end by loop::fly —
//     the sim at its dt, monitors 1 Hz, diagnosis 0.5 Hz, decision every 2 s, executive 10 Hz —
//     reported as simulated seconds per wall second (and per CPU second). Each run reads the
//     scenario's files, as `haven simulate` does.
//   Campaign/runs: loop::run_campaign of N varied runs on 2 threads (jobs = 2), run once; the
//     wall time, the outcomes, the validator violations and the decision latency percentiles
//     of summarize() as counters.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include <benchmark/benchmark.h>

#include "haven/loop/campaign.hpp"
#include "haven/loop/closed_loop.hpp"
#include "haven/sim/scenario.hpp"

namespace {

using namespace haven;

const sim::Scenario& scenario() {
  static const sim::Scenario s = [] {
    auto r = sim::load_scenario(std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/scenario.yaml");
    if (!r) {
      std::fprintf(stderr, "bench_loop: %s\n", r.error().message.c_str());
      std::abort();
    }
    return std::move(*r);
  }();
  return s;
}

double wall_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double process_cpu_s() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void Fly(benchmark::State& st) {
  const auto& s = scenario();
  double sim_s = 0, wall_s = 0, cpu_s = 0;
  std::string outcome;
  std::size_t decisions = 0;
  for (auto _ : st) {
    const double w0 = wall_now_s(), c0 = process_cpu_s();
    auto r = loop::fly(s);
    wall_s += wall_now_s() - w0;
    cpu_s += process_cpu_s() - c0;
    if (!r) {
      st.SkipWithError(r.error().message.c_str());
      return;
    }
    sim_s += r->end_t_s;
    decisions = r->decisions;
    outcome = std::string(loop::to_string(r->outcome)) + " " + r->site;
    benchmark::DoNotOptimize(r);
  }
  st.counters["sim_s"] = sim_s / static_cast<double>(st.iterations());
  st.counters["x_real_time_wall"] = sim_s / wall_s;
  st.counters["x_real_time_cpu"] = sim_s / cpu_s;
  st.counters["decisions"] = static_cast<double>(decisions);
  st.SetLabel(outcome);
}
BENCHMARK(Fly)->Unit(benchmark::kMillisecond)->Iterations(5);

void Campaign(benchmark::State& st) {
  const auto& s = scenario();
  loop::CampaignOptions o;
  o.runs = static_cast<std::size_t>(st.range(0));
  o.seed = 1;
  o.jobs = 2;
  o.wall_clock_s = wall_now_s;
  loop::Summary sum;
  double wall_s = 0;
  for (auto _ : st) {
    const double w0 = wall_now_s();
    const auto result = loop::run_campaign(s, o);
    wall_s = wall_now_s() - w0;
    sum = loop::summarize(result);
  }
  st.counters["wall_s"] = wall_s;
  st.counters["runs"] = static_cast<double>(sum.runs);
  st.counters["violations"] = static_cast<double>(sum.validator_violations);
  st.counters["unsafe"] = static_cast<double>(sum.unsafe_runs.size());
  for (const auto& [name, n] : sum.outcomes) st.counters["n_" + name] = static_cast<double>(n);
  if (sum.latency_p50_s) st.counters["lat_p50_us"] = *sum.latency_p50_s * 1e6;
  if (sum.latency_p99_s) st.counters["lat_p99_us"] = *sum.latency_p99_s * 1e6;
  if (sum.latency_max_s) st.counters["lat_max_us"] = *sum.latency_max_s * 1e6;
}
// Run once: a campaign is minutes of CPU on a shared machine.
BENCHMARK(Campaign)
    ->ArgName("runs")
    ->Arg(20)
    ->Arg(200)
    ->Arg(1000)
    ->Iterations(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kSecond);

}  // namespace
