// bench-depends: validation planning world routing prognostics fml core
// The Decision Maker's cost (docs/performance/planning.md):
//   CaseStudy/{first,best}: the LIDAR-BAD decision of the miniature case study (validation
//     included, every emitted plan is validated), 1,000 decisions per iteration with median,
//     p99 and max as counters;
//   Scaling/W/S/V: waypoints × landing sites × reserved volumes, a healthy aircraft (follow the
//     whole plan) and a LIDAR-BAD one (divert), brief runs.
#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "haven/planning/detail/test_fixtures.hpp"
#include "haven/planning/search.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/validation/detail/test_world.hpp"
#include "haven/validation/validate.hpp"

namespace {

using namespace haven;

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
    w.altitude = {12, core::AltitudeReference::agl};
    w.speed_mps = 10;
    plan.waypoints.push_back(w);
  }
  plan.survey_functions.clear();
  return d;
}

void Scaling(benchmark::State& st) {
  const Problem p = make(scaled(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)),
                                static_cast<int>(st.range(2))),
                         st.range(3) != 0);
  planning::WorldAirspace air(p.world);
  planning::PrognosticsEnergy energy(s1000());
  for (auto _ : st) {
    auto d = decide(p, planning::SearchMode::first, air, energy);
    benchmark::DoNotOptimize(d);
    st.counters["expanded"] = static_cast<double>(d.trace.expanded);
  }
}
BENCHMARK(Scaling)
    ->ArgsProduct({{10, 100, 1000}, {3, 30, 300}, {10, 1000, 10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
