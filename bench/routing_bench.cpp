// bench-depends: routing world core omplbench
// Routing with 10 / 100 / 1,000 keep-out polygons: time per query and path length (goal:
// 1,000 polygons < 5 ms per query), compared with OMPL's RRT* on the same scenes. OMPL is used
// here only (TOOLCHAIN.md: link libompl directly); its planners run to their time budget and are
// not repeatable bit for bit.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <boost/geometry/index/rtree.hpp>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "haven/routing/router.hpp"

namespace {

using namespace haven::routing;
namespace bgi = boost::geometry::index;

constexpr double kMarginM = 5.0;

struct BenchScene {
  Scene scene;
  double side_m = 0;
  Point start, goal;
};

// N random convex hexagons (radius 20-60 m) at constant density: side = 300 sqrt(N) m. The
// query runs corner to corner, across about sqrt(N) of them.
BenchScene make_scene(int n) {
  BenchScene s;
  s.side_m = 300.0 * std::sqrt(static_cast<double>(n));
  s.start = Point(5, 5);
  s.goal = Point(s.side_m - 5, s.side_m - 5);
  std::mt19937 rng(20261213u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> pos(0, s.side_m), rad(20, 60), ang(0, 2 * M_PI);
  while (static_cast<int>(s.scene.keep_outs.size()) < n) {
    const Point c(pos(rng), pos(rng));
    const double r = rad(rng);
    if (bg::distance(c, s.start) < r + 3 * kMarginM || bg::distance(c, s.goal) < r + 3 * kMarginM)
      continue;
    std::vector<double> a;
    for (int k = 0; k < 6; ++k) a.push_back(ang(rng));
    std::sort(a.begin(), a.end());
    Polygon p;
    for (double t : a)
      bg::append(p.outer(), Point(c.x() + r * std::cos(t), c.y() + r * std::sin(t)));
    bg::append(p.outer(), p.outer().front());
    bg::correct(p);
    Polygon hull;
    bg::convex_hull(p, hull);
    s.scene.keep_outs.push_back({"k" + std::to_string(s.scene.keep_outs.size()), hull});
  }
  return s;
}

const BenchScene& scene(int n) {
  static std::map<int, BenchScene> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, make_scene(n)).first;
  return it->second;
}

void BM_RouterBuild(benchmark::State& state) {
  const BenchScene& s = scene(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto router = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
    benchmark::DoNotOptimize(router);
  }
}

void BM_RouterQuery(benchmark::State& state) {
  const BenchScene& s = scene(static_cast<int>(state.range(0)));
  const std::size_t alternatives = static_cast<std::size_t>(state.range(1));
  auto router = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
  if (!router) std::abort();
  RouteResult result;
  for (auto _ : state) {
    result = router->route(s.start, s.goal, alternatives);
    benchmark::DoNotOptimize(result);
  }
  state.counters["length_m"] = result.routes.empty() ? -1 : result.routes[0].length_m;
  state.counters["straight_m"] = bg::distance(s.start, s.goal);
  state.counters["routes"] = static_cast<double>(result.routes.size());
  state.counters["polygons_used"] = static_cast<double>(result.polygons_considered);
  state.counters["searches"] = static_cast<double>(result.searches);
}

// The same query, each time on a router that has answered nothing yet: a Router keeps what it
// learns about vertex-to-vertex segments across queries, so BM_RouterQuery (one router, the
// query repeated) is the steady state of a planner that keeps its router from one decision to
// the next, and this is the first query after the keep-outs change. The build is not timed.
void BM_RouterQueryCold(benchmark::State& state) {
  const BenchScene& s = scene(static_cast<int>(state.range(0)));
  const std::size_t alternatives = static_cast<std::size_t>(state.range(1));
  RouteResult result;
  for (auto _ : state) {
    state.PauseTiming();
    auto built = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
    if (!built) std::abort();
    std::optional<Router> router(std::move(*built));
    state.ResumeTiming();
    result = router->route(s.start, s.goal, alternatives);
    benchmark::DoNotOptimize(result);
    state.PauseTiming();
    router.reset();  // destroyed outside the timing
    state.ResumeTiming();
  }
  state.counters["length_m"] = result.routes.empty() ? -1 : result.routes[0].length_m;
  state.counters["routes"] = static_cast<double>(result.routes.size());
  state.counters["searches"] = static_cast<double>(result.searches);
}

// The scene with the goal walled in (four overlapping walls, 5 m thick, 15 m from it on every
// side): no route exists. Cold, each query on a router that has answered nothing (the search
// finds no path); warm, one router asked again, as a planner asks every decision cycle for a
// landing site behind others' volumes (a router of a tabulated graph — the 10-polygon scene —
// keeps the vertices connected to the goal after the first no-path answer and then tests only
// the start's segments to them: `searches` 0; the larger scenes search every time).
void BM_RouterNoPath(benchmark::State& state) {
  BenchScene s = scene(static_cast<int>(state.range(0)));
  const bool warm = state.range(1) != 0;
  const double gx = s.goal.x(), gy = s.goal.y();
  auto wall = [&](double x0, double y0, double x1, double y1) {
    Polygon p;
    for (const Point& q :
         {Point(x0, y0), Point(x0, y1), Point(x1, y1), Point(x1, y0), Point(x0, y0)})
      bg::append(p.outer(), q);
    bg::correct(p);
    s.scene.keep_outs.push_back({"wall" + std::to_string(s.scene.keep_outs.size()), p});
  };
  wall(gx - 20, gy - 20, gx + 20, gy - 15);
  wall(gx - 20, gy + 15, gx + 20, gy + 20);
  wall(gx - 20, gy - 20, gx - 15, gy + 20);
  wall(gx + 15, gy - 20, gx + 20, gy + 20);
  auto built = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
  if (!built) std::abort();
  std::optional<Router> router(std::move(*built));
  RouteResult result = router->route(s.start, s.goal);
  if (result.status != RouteStatus::no_path) std::abort();
  for (auto _ : state) {
    if (!warm) {
      state.PauseTiming();
      auto fresh = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
      if (!fresh) std::abort();
      router.emplace(std::move(*fresh));
      state.ResumeTiming();
    }
    result = router->route(s.start, s.goal);
    benchmark::DoNotOptimize(result);
  }
  state.counters["searches"] = static_cast<double>(result.searches);
}

// RRT* on the same grown polygons (validity = not strictly inside any), with a time budget.
void BM_OmplRrtStar(benchmark::State& state) {
  namespace ob = ompl::base;
  namespace og = ompl::geometric;
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const BenchScene& s = scene(static_cast<int>(state.range(0)));
  const double budget_s = static_cast<double>(state.range(1)) / 1000.0;
  auto router = Router::build(s.scene, RouterOptions{.margin_m = kMarginM});
  if (!router) std::abort();
  const double exact = router->route(s.start, s.goal).routes.at(0).length_m;
  const std::vector<Polygon>& grown = router->grown_keep_outs();
  using Value = std::pair<Box, std::size_t>;
  std::vector<Value> values;
  for (std::size_t i = 0; i < grown.size(); ++i)
    values.emplace_back(bg::return_envelope<Box>(grown[i]), i);
  const bgi::rtree<Value, bgi::quadratic<16>> index(values.begin(), values.end());

  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0.0);
  bounds.setHigh(s.side_m);
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&](const ob::State* state_) {
    const auto* r = state_->as<ob::RealVectorStateSpace::StateType>();
    const Point p(r->values[0], r->values[1]);
    for (auto it = index.qbegin(bgi::intersects(p)); it != index.qend(); ++it)
      if (strictly_inside(p, grown[it->second])) return false;
    return true;
  });
  // Motion checks every 0.5 m.
  si->setStateValidityCheckingResolution(0.5 / space->getMaximumExtent());
  si->setup();
  double total_length = 0;
  int solved = 0, runs = 0;
  for (auto _ : state) {
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> start(space), goal(space);
    start[0] = s.start.x();
    start[1] = s.start.y();
    goal[0] = s.goal.x();
    goal[1] = s.goal.y();
    pdef->setStartAndGoalStates(start, goal, 1.0);
    pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
    auto planner = std::make_shared<og::RRTstar>(si);
    planner->setProblemDefinition(pdef);
    planner->setup();
    planner->solve(ob::timedPlannerTerminationCondition(budget_s));
    ++runs;
    if (pdef->hasExactSolution()) {
      ++solved;
      total_length += pdef->getSolutionPath()->length();
    }
  }
  state.counters["exact_m"] = exact;
  state.counters["solved_fraction"] = runs ? static_cast<double>(solved) / runs : 0;
  state.counters["length_m"] = solved ? total_length / solved : -1;
  state.counters["excess_pct"] = solved ? 100.0 * (total_length / solved / exact - 1.0) : -1;
}

BENCHMARK(BM_RouterBuild)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RouterQuery)
    ->Args({10, 0})
    ->Args({100, 0})
    ->Args({1000, 0})
    ->Args({10, 2})
    ->Args({100, 2})
    ->Args({1000, 2})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RouterQueryCold)
    ->Args({100, 0})
    ->Args({1000, 0})
    ->Args({1000, 2})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RouterNoPath)->ArgsProduct({{10, 100, 1000}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OmplRrtStar)
    ->Args({10, 100})
    ->Args({100, 100})
    ->Args({1000, 100})
    ->Args({1000, 1000})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

}  // namespace
