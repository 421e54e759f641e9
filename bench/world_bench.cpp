// bench-depends: world core
// World queries with 10, 1,000 and 100,000 volumes (indexed vs linear) and the import of
// 100,000 volumes into the on-board database. Figures: docs/performance/world.md.
#include <cmath>
#include <map>
#include <random>

#include <benchmark/benchmark.h>

#include "haven/world/db.hpp"
#include "haven/world/world.hpp"

namespace {

using namespace haven;

constexpr core::LatLon kOrigin{37.4122, -122.0556};

// N square-ish volumes (4–8 vertices, 20–120 m across) over a field whose area grows with N, so
// that the density (about 45 per km²) and the work per query stay those of a busy UTM sky.
world::WorldData scene(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const double side = std::sqrt(static_cast<double>(n)) * 150.0;
  std::uniform_real_distribution<double> pos(-side / 2, side / 2), size(10, 60), alt(0, 100);
  std::uniform_int_distribution<int> sides(4, 8);
  const core::LocalFrame frame(kOrigin);
  world::WorldData d;
  d.origin = kOrigin;
  d.datum.home_amsl_m = 10;
  for (int i = 0; i < n; ++i) {
    world::AirspaceVolume v;
    v.id = "v" + std::to_string(i);
    const double cx = pos(rng), cy = pos(rng), r = size(rng);
    const int k = sides(rng);
    for (int j = 0; j < k; ++j) {
      const double a = 2 * M_PI * j / k;
      v.footprint.ring.push_back(frame.to_latlon(cx + r * std::cos(a), cy + r * std::sin(a)));
    }
    const double lo = alt(rng);
    v.band.lower = {lo, core::AltitudeReference::amsl};
    v.band.upper = {lo + 50, core::AltitudeReference::amsl};
    v.window = {0, 3600};
    d.volumes.push_back(std::move(v));
  }
  return d;
}

const world::World& world_of(int n) {
  static std::map<int, world::World> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, *world::World::build(scene(n, 7))).first;
  return it->second;
}

std::vector<std::pair<world::FlightPoint, world::FlightPoint>> legs(int n) {
  std::mt19937 rng(11);
  const double side = std::sqrt(static_cast<double>(n)) * 150.0;
  std::uniform_real_distribution<double> pos(-side / 2, side / 2), dir(0, 2 * M_PI), alt(0, 150);
  std::vector<std::pair<world::FlightPoint, world::FlightPoint>> out;
  for (int i = 0; i < 1024; ++i) {
    const double x = pos(rng), y = pos(rng), a = dir(rng);
    // 200 m legs: the planner's legs between waypoints or route corners.
    out.push_back({{world::Point2(x, y), alt(rng), 100},
                   {world::Point2(x + 200 * std::cos(a), y + 200 * std::sin(a)), alt(rng), 140}});
  }
  return out;
}

void BM_PointQuery(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto lookup = state.range(1) ? world::Lookup::indexed : world::Lookup::linear;
  const world::World& w = world_of(n);
  const auto l = legs(n);
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    hits += w.volumes_at(l[i++ & 1023].first, lookup).size();
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(lookup == world::Lookup::indexed ? "indexed" : "linear");
}

void BM_SegmentQuery(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto lookup = state.range(1) ? world::Lookup::indexed : world::Lookup::linear;
  const world::World& w = world_of(n);
  const auto l = legs(n);
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    const auto& [a, b] = l[i++ & 1023];
    hits += w.volumes_crossed(a, b, lookup).size();
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(lookup == world::Lookup::indexed ? "indexed" : "linear");
}

void BM_Build(benchmark::State& state) {
  const auto d = scene(static_cast<int>(state.range(0)), 7);
  for (auto _ : state) {
    auto w = world::World::build(d);
    benchmark::DoNotOptimize(w);
  }
}

void BM_ImportIntoDatabase(benchmark::State& state) {
  const auto d = scene(static_cast<int>(state.range(0)), 7);
  for (auto _ : state) {
    auto db = world::Database::open(":memory:");
    auto ok = db->import(d);
    if (!ok) state.SkipWithError("import failed");
  }
}

void BM_LoadFromDatabase(benchmark::State& state) {
  const auto d = scene(static_cast<int>(state.range(0)), 7);
  auto db = world::Database::open(":memory:");
  if (!db->import(d)) state.SkipWithError("import failed");
  for (auto _ : state) {
    auto w = db->load();
    benchmark::DoNotOptimize(w);
  }
}

BENCHMARK(BM_PointQuery)->ArgsProduct({{10, 1000, 100000}, {1, 0}});
BENCHMARK(BM_SegmentQuery)->ArgsProduct({{10, 1000, 100000}, {1, 0}});
BENCHMARK(BM_Build)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ImportIntoDatabase)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LoadFromDatabase)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
