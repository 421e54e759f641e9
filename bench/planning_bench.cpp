// bench-depends: validation planning world io routing prognostics fml core
// The Decision Maker's cost (docs/performance/planning.md):
//   S1000/{lidar_bad,ambiguity}/{first,best}: the REAL case-study decisions, built from the
//     files of examples/s1000 the way `haven plan` and the on-board decision app build them
//     (model.fml.yaml, the world files + mission.plan, states/*.json, health/*.json, the
//     validator as checker), without a search trace; 1,000 decisions per mode with median,
//     p90, p99 and max as counters; S1000Traced/...: the same with the trace the on-board app
//     keeps for its report; beside each decision a fixed computation of the decision's length
//     is timed the same way (the noise_* counters): the tail the machine itself adds then;
//   CaseStudy/{first,best}: the same decision on the miniature world of the tests;
//   Scaling/W/S/V/lidar_bad: waypoints, landing sites, reserved volumes (one dimension at a time
//     and the 1,000 × 300 × 10,000 corner), a healthy aircraft (follow the whole plan) and a
//     LIDAR-BAD one, with the peak heap in use during a decision;
//   Budget/N/lidar_bad (and BudgetUnpruned, with a one-node trace, which turns best mode's
//     pruning off): a decision over 300 sites in best mode with a node budget of N, to show
//     that the search's memory does not grow with the nodes it explores.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <malloc.h>

#include "haven/core/file.hpp"
#include "haven/fml/load.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/planning/detail/test_fixtures.hpp"
#include "haven/planning/inputs.hpp"
#include "haven/planning/search.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/validation/detail/test_world.hpp"
#include "haven/validation/validate.hpp"
#include "haven/world/load.hpp"

// Heap accounting for the peak-memory figures (Scaling, Budget): bytes live and the high-water
// mark since the last reset, by malloc_usable_size. Off while the latency benchmarks run, so
// their timings carry only one branch per allocation.
namespace {
bool g_counting = false;
std::atomic<long long> g_live_bytes{0};
std::atomic<long long> g_peak_bytes{0};

void* counted_alloc(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  if (g_counting) {
    const auto size = static_cast<long long>(malloc_usable_size(p));
    const long long live = g_live_bytes.fetch_add(size) + size;
    long long peak = g_peak_bytes.load(std::memory_order_relaxed);
    while (live > peak && !g_peak_bytes.compare_exchange_weak(peak, live)) {
    }
  }
  return p;
}
void counted_free(void* p) noexcept {
  if (!p) return;
  if (g_counting) g_live_bytes.fetch_sub(static_cast<long long>(malloc_usable_size(p)));
  std::free(p);
}
// Starts counting (live bytes relative to now) and resets the high-water mark; returns the
// baseline. Blocks freed later that were allocated before are subtracted too, so the figure
// is the peak of (allocated − freed) since the reset.
long long reset_peak() {
  g_counting = true;
  const long long live = g_live_bytes.load();
  g_peak_bytes.store(live);
  return live;
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }

namespace {

using namespace haven;

std::string example(const std::string& rel) {
  return std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/" + rel;
}

template <class T>
T must(core::Result<T> r, const char* what) {
  if (!r) {
    std::fprintf(stderr, "bench_planning: %s: %s\n", what, r.error().message.c_str());
    std::abort();
  }
  return std::move(*r);
}

// The case study from its files, as apps/haven/plan_inputs.cpp builds it for `haven plan`.
struct S1000Problem {
  fml::CompiledModel model;
  std::unique_ptr<world::World> world;
  prognostics::Aircraft aircraft;
  planning::Mission mission;
  planning::State state;
  planning::Health health;
  planning::AircraftLimits limits;
};

std::unique_ptr<S1000Problem> load_s1000(const std::string& situation) {
  auto p = std::make_unique<S1000Problem>();
  p->model = must(fml::load_compiled_model(example("model.fml.yaml")), "model");
  const std::string mission_path = example("mission.plan");
  const auto mission_data = must(io::read_world_file(mission_path), "mission");
  p->world = std::make_unique<world::World>(
      must(world::load_world({example("world/field.geojson"), example("world/fence.geojson"),
                              example("world/others.f3548.json"), mission_path}),
           "world"));
  p->aircraft = must(prognostics::load_aircraft(example("aircraft.yaml")), "aircraft");
  p->limits = planning::limits_from_aircraft(p->aircraft);

  const std::string state_path = example("states/" + situation + ".json");
  const auto sf = must(
      planning::parse_state(must(core::read_text_file(state_path), "state"), state_path), "state");
  const auto enu = p->world->to_enu(sf.position);
  p->state.position = {enu.x(), enu.y(),
                       must(p->world->to_amsl_m(sf.altitude, sf.position), "altitude")};
  p->state.ground_speed_mps = sf.ground_speed_mps;
  p->state.t_s = sf.t_s;
  p->state.soc_fraction = sf.soc_fraction;
  p->state.soc_sigma = sf.soc_sigma;
  p->state.mode = sf.mode;
  p->state.tags_here = sf.tags_here;
  p->state.recoveries_used = sf.recoveries_used;
  p->state.procedures_flown = sf.procedures_flown;
  const world::FlightPlan* plan = p->world->find_plan(mission_data.plans.front().name);
  if (!plan) std::abort();
  std::size_t next = sf.next_waypoint_index.value_or(0);
  if (sf.next_waypoint_name)
    for (std::size_t i = 0; i < plan->waypoints.size(); ++i)
      if (plan->waypoints[i].name == *sf.next_waypoint_name) next = i;
  p->mission = planning::mission_from_plan(*plan, next);

  const std::string health_path = example("health/" + situation + ".json");
  const auto hf =
      must(planning::parse_health(must(core::read_text_file(health_path), "health"), health_path),
           "health");
  p->health = must(planning::resolve_health(hf, p->model), "health");
  return p;
}

std::string summary(const planning::Decision& d) {
  std::string s = std::string(planning::to_string(d.status)) + " [";
  for (std::size_t i = 0; i < d.plan.schemas.size(); ++i) s += (i ? " " : "") + d.plan.schemas[i];
  s += "] " + std::string(planning::to_string(d.plan.terminal));
  if (!d.plan.site.empty()) s += " " + d.plan.site;
  // The route and margin too, so that a change of the search that must keep the plan shows it.
  if (!d.plan.route.empty())
    s += fmt::format(" {} margin {:.6f} {:.6f} s", d.plan.route, d.plan.energy_margin,
                     d.plan.duration_s);
  return s;
}

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

// Median, p99 and max of a sample, as counters named <prefix>_median_us etc.
void percentiles(benchmark::State& st, std::vector<double> us, const std::string& prefix) {
  std::sort(us.begin(), us.end());
  st.counters[prefix + "median_us"] = us[us.size() / 2];
  // p90 too: on this VM a decision that meets an interrupt costs a fixed ~20 µs more
  // (docs/performance/planning.md, session 5), so p99 sits that far above p90 whenever more
  // than 1 % of the decisions meet one.
  st.counters[prefix + "p90_us"] = us[us.size() * 90 / 100];
  st.counters[prefix + "p99_us"] = us[us.size() * 99 / 100];
  st.counters[prefix + "max_us"] = us.back();
}

// The machine's own tail, measured in the same moments as the decisions: a chain of dependent
// multiply-adds that touches no memory, as long as a warm decision (`iterations`, calibrated on
// the median of 21), timed right after each decision exactly as the decision is. Its p90 / p99
// above its median are what interrupts and vCPU stops added to any computation of that length in
// those moments: the VM's speed state and stops change within seconds, so a probe run before or
// after the decisions would see other moments.
struct NoiseProbe {
  long iterations = 0;
  double x = 1.0;
  void run() {
    for (long k = 0; k < iterations; ++k) x = x * 1.0000001 + 1e-9;
    benchmark::DoNotOptimize(x);
  }
  // As many iterations as take `target_us` of this thread's CPU time now (the least of five
  // timings, so that a stop during one does not shorten the probe).
  void calibrate(double target_us) {
    constexpr long kTrial = 20000;
    double least_us = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 5; ++i) {
      iterations = kTrial;
      const double c0 = thread_cpu_us();
      run();
      least_us = std::min(least_us, thread_cpu_us() - c0);
    }
    iterations = least_us > 0 ? static_cast<long>(target_us / least_us * kTrial) : 0;
  }
};

// One decision as Onboard::decision_step makes it (onboard.cpp): the validator is the checker,
// every emitted plan is validated. Without a trace (`trace_cap = 0`: the decision a flight
// computer that logs no search tree runs, and the figure of the goal), or, `traced`, with the
// trace the on-board app keeps for the report (Options' default cap): then best mode judges
// every candidate, so that the trace shows each, and skips none.
void decision(benchmark::State& st, const std::string& situation, planning::SearchMode mode,
              bool traced) {
  const auto p = load_s1000(situation);
  const planning::WorldAirspace air(*p->world);
  const planning::PrognosticsEnergy energy(p->aircraft);
  // Built once, as the on-board app keeps them (the planner's and the validator's).
  const auto battery = std::make_shared<const prognostics::Predictor>(p->aircraft.predictor());
  auto decide_once = [&] {
    planning::Options o;
    o.mode = mode;
    if (!traced) o.trace_cap = 0;
    o.checker = validation::make_checker(*p->world, &p->aircraft, &p->model, &p->health, &p->state,
                                         validation::options_for(p->aircraft), battery);
    return planning::decide({p->model, p->mission, p->state, p->health, air, energy, p->limits}, o);
  };
  const auto first = decide_once();  // warms the routers' cache, as on board after cycle 1
  NoiseProbe probe;
  {
    std::vector<double> warm_us;  // a warm decision's length (the median of 21), for the probe
    for (int i = 0; i < 21; ++i) {
      const double c0 = thread_cpu_us();
      benchmark::DoNotOptimize(decide_once());
      warm_us.push_back(thread_cpu_us() - c0);
    }
    std::nth_element(warm_us.begin(), warm_us.begin() + 10, warm_us.end());
    probe.calibrate(warm_us[10]);
  }
  // Wall time per decision (what the loop waits for) and this thread's CPU time (what the
  // decision costs, without the time the shared machine gave to other processes).
  std::vector<double> wall_us, cpu_us, noise_us;
  std::size_t expanded = 0;
  for (auto _ : st) {
    wall_us.clear();
    cpu_us.clear();
    noise_us.clear();
    for (int i = 0; i < 1000; ++i) {
      const double c0 = thread_cpu_us();
      const auto t0 = std::chrono::steady_clock::now();
      auto d = decide_once();
      wall_us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      cpu_us.push_back(thread_cpu_us() - c0);
      expanded = d.trace.expanded;
      benchmark::DoNotOptimize(d);
      const double n0 = thread_cpu_us();
      probe.run();
      noise_us.push_back(thread_cpu_us() - n0);
    }
  }
  percentiles(st, wall_us, "");
  percentiles(st, cpu_us, "cpu_");
  percentiles(st, noise_us, "noise_");
  // The probe's length: fewer iterations for the same decision time mean a slower VM state.
  st.counters["noise_iterations"] = static_cast<double>(probe.iterations);
  st.counters["expanded"] = static_cast<double>(expanded);
  st.counters["validated"] = first.plan.validated ? 1 : 0;
  st.SetLabel(summary(first));
}
// Each configuration runs once: its 1,000 decisions are the repetitions.
void once(benchmark::internal::Benchmark* b) { b->Iterations(1)->Unit(benchmark::kMillisecond); }

void S1000(benchmark::State& st, const std::string& situation, planning::SearchMode mode) {
  decision(st, situation, mode, false);
}
void S1000Traced(benchmark::State& st, const std::string& situation, planning::SearchMode mode) {
  decision(st, situation, mode, true);
}
BENCHMARK_CAPTURE(S1000, lidar_bad / first, "lidar_bad", planning::SearchMode::first)->Apply(once);
BENCHMARK_CAPTURE(S1000, lidar_bad / best, "lidar_bad", planning::SearchMode::best)->Apply(once);
BENCHMARK_CAPTURE(S1000, ambiguity / first, "ambiguity", planning::SearchMode::first)->Apply(once);
BENCHMARK_CAPTURE(S1000, ambiguity / best, "ambiguity", planning::SearchMode::best)->Apply(once);
BENCHMARK_CAPTURE(S1000Traced, lidar_bad / first, "lidar_bad", planning::SearchMode::first)
    ->Apply(once);
BENCHMARK_CAPTURE(S1000Traced, lidar_bad / best, "lidar_bad", planning::SearchMode::best)
    ->Apply(once);
BENCHMARK_CAPTURE(S1000Traced, ambiguity / first, "ambiguity", planning::SearchMode::first)
    ->Apply(once);
BENCHMARK_CAPTURE(S1000Traced, ambiguity / best, "ambiguity", planning::SearchMode::best)
    ->Apply(once);

const prognostics::Aircraft& s1000() {
  static const prognostics::Aircraft a =
      *prognostics::load_aircraft(std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/aircraft.yaml");
  return a;
}

struct Problem {
  fml::CompiledModel model = planning::testing::s1000_model();
  world::World world;
  planning::Mission mission;
  planning::State state;
  planning::Health health;
  planning::AircraftLimits limits = planning::limits_from_aircraft(s1000());
};

Problem make(world::WorldData data, bool lidar_bad) {
  Problem p;
  p.world = *world::World::build(std::move(data));
  p.mission = planning::mission_from_plan(p.world.plans().front(), 1);
  p.state.position = {0, 0, 4};
  p.state.t_s = 1000;
  p.state.soc_fraction = 0.8;
  p.state.mode = "auto";
  p.health.labels.assign(p.model.faults.size(), planning::FaultLabel::good);
  if (lidar_bad) p.health.labels[planning::testing::Ids::lidar] = planning::FaultLabel::bad;
  return p;
}

planning::Decision decide(const Problem& p, planning::SearchMode mode,
                          const planning::WorldAirspace& air, const planning::EnergyModel& energy) {
  planning::Options o;
  o.mode = mode;
  o.trace_cap = 0;  // the on-board cycle needs no trace
  o.checker = validation::make_checker(p.world, &s1000(), &p.model, &p.health, &p.state,
                                       validation::options_for(s1000()));
  return planning::decide({p.model, p.mission, p.state, p.health, air, energy, p.limits}, o);
}

void CaseStudy(benchmark::State& st, planning::SearchMode mode) {
  const Problem p = make(validation::testing::case_world(), true);
  planning::WorldAirspace air(p.world);  // routers are cached across decisions, as on board
  planning::PrognosticsEnergy energy(s1000());
  std::vector<double> us;
  for (auto _ : st) {
    us.clear();
    for (int i = 0; i < 1000; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      auto d = decide(p, mode, air, energy);
      benchmark::DoNotOptimize(d);
      us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::sort(us.begin(), us.end());
  st.counters["median_us"] = us[us.size() / 2];
  st.counters["p99_us"] = us[us.size() * 99 / 100];
  st.counters["max_us"] = us.back();
}
BENCHMARK_CAPTURE(CaseStudy, first, planning::SearchMode::first)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(CaseStudy, best, planning::SearchMode::best)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

world::WorldData scaled(int waypoints, int sites, int volumes) {
  const core::LocalFrame f(validation::testing::kOrigin);
  auto d = validation::testing::case_world({false, false});
  d.volumes.resize(1);  // the own volume only
  d.volumes[0].footprint = validation::testing::rect(-100, -100, 2100, 2100);
  d.sites.clear();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-500, 2500);
  for (int i = 0; i < sites; ++i)
    d.sites.push_back(validation::testing::site("s" + std::to_string(i), u(rng), u(rng)));
  for (int i = 0; i < volumes; ++i) {
    // Small volumes far from the survey area (so the mission stays feasible) but in the index.
    const double x = 3000 + u(rng) * 4, y = 3000 + u(rng) * 4;
    d.volumes.push_back(
        validation::testing::volume("v" + std::to_string(i), world::VolumeKind::reserved_other,
                                    validation::testing::rect(x, y, x + 20, y + 20), 0, 120));
  }
  auto& plan = d.plans.front();
  plan.waypoints.clear();
  for (int i = 0; i < waypoints; ++i) {
    world::PlanWaypoint w;
    w.name = "w" + std::to_string(i);
    const int row = i / 10, col = (row % 2) ? 9 - i % 10 : i % 10;
    w.position = f.to_latlon(col * 2.0, row * 2.0);
    w.altitude = {4, core::AltitudeReference::agl};
    w.speed_mps = 10;
    plan.waypoints.push_back(w);
  }
  plan.survey_functions.clear();
  return d;
}

planning::Decision decide_scaled(const Problem& p, planning::SearchMode mode,
                                 const planning::WorldAirspace& air,
                                 const planning::EnergyModel& energy, std::size_t max_nodes,
                                 std::size_t trace_cap) {
  planning::Options o;
  o.mode = mode;
  o.trace_cap = trace_cap;
  o.budget.max_nodes = max_nodes;
  o.checker = validation::make_checker(p.world, &s1000(), &p.model, &p.health, &p.state,
                                       validation::options_for(s1000()));
  return planning::decide({p.model, p.mission, p.state, p.health, air, energy, p.limits}, o);
}

// Time per decision and the peak heap the decision adds above what was live before it (the
// world, its index and the routers' cache are built beforehand and not counted).
void run_scaled(benchmark::State& st, const Problem& p, planning::SearchMode mode,
                std::size_t max_nodes, std::size_t trace_cap = 0) {
  planning::WorldAirspace air(p.world);
  planning::PrognosticsEnergy energy(s1000());
  {
    // Fills the routers' cache.
    auto warm = decide_scaled(p, mode, air, energy, max_nodes, trace_cap);
    benchmark::DoNotOptimize(warm);
  }
  long long peak = 0;
  std::size_t expanded = 0;
  bool validated = false;
  std::string label;
  for (auto _ : st) {
    const long long base = reset_peak();
    auto d = decide_scaled(p, mode, air, energy, max_nodes, trace_cap);
    peak = std::max(peak, g_peak_bytes.load() - base);
    g_counting = false;
    expanded = d.trace.expanded;
    validated = d.plan.validated;
    label = summary(d);
    benchmark::DoNotOptimize(d);
  }
  st.counters["expanded"] = static_cast<double>(expanded);
  st.counters["peak_heap_KiB"] = static_cast<double>(peak) / 1024.0;
  st.counters["validated"] = validated ? 1 : 0;
  if (label.size() > 60) label = label.substr(0, 57) + "...";
  st.SetLabel(label);
}

void Scaling(benchmark::State& st) {
  const Problem p = make(scaled(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)),
                                static_cast<int>(st.range(2))),
                         st.range(3) != 0);
  run_scaled(st, p, planning::SearchMode::first, 200000);
}
// One dimension at a time from 10 waypoints × 3 sites × 10 volumes, then the goal's corner.
BENCHMARK(Scaling)
    ->ArgNames({"wp", "sites", "volumes", "lidar_bad"})
    ->ArgsProduct({{10, 100, 1000}, {3}, {10}, {0, 1}})
    ->ArgsProduct({{10}, {30, 300}, {10}, {0, 1}})
    ->ArgsProduct({{10}, {3}, {100, 1000, 10000}, {0, 1}})
    ->ArgsProduct({{1000}, {300}, {10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// Best mode over 300 sites, healthy (follow the mission, many alternatives to rank) and LIDAR
// BAD (divert): the node budget bounds how much is explored; the peak heap should stay flat
// while `expanded` grows (the search keeps only the active path).
void Budget(benchmark::State& st) {
  static const Problem healthy = make(scaled(10, 300, 10), false);
  static const Problem lidar_bad = make(scaled(10, 300, 10), true);
  run_scaled(st, st.range(1) ? lidar_bad : healthy, planning::SearchMode::best,
             static_cast<std::size_t>(st.range(0)));
}
BENCHMARK(Budget)
    ->ArgNames({"max_nodes", "lidar_bad"})
    ->ArgsProduct({{10, 100, 1000, 10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// The same with a trace of one node: best mode then judges every candidate (its pruning works
// only without a trace), so the search explores thousands of nodes while the trace stays one
// node — what the peak heap shows is the search's own memory.
void BudgetUnpruned(benchmark::State& st) {
  static const Problem healthy = make(scaled(10, 300, 10), false);
  static const Problem lidar_bad = make(scaled(10, 300, 10), true);
  run_scaled(st, st.range(1) ? lidar_bad : healthy, planning::SearchMode::best,
             static_cast<std::size_t>(st.range(0)), 1);
}
BENCHMARK(BudgetUnpruned)
    ->ArgNames({"max_nodes", "lidar_bad"})
    ->ArgsProduct({{10, 100, 1000, 10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
