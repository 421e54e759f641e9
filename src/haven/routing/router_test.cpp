#include "haven/routing/router.hpp"

#include <cmath>
#include <limits>
#include <queue>

#include <boost/geometry/algorithms/point_on_surface.hpp>
#include <boost/geometry/geometries/linestring.hpp>
#include <boost/geometry/geometries/multi_linestring.hpp>
#include <boost/geometry/geometries/segment.hpp>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/routing/detail/geometry.hpp"

namespace haven::routing {
namespace {

using ::testing::HasSubstr;
using Linestring = bg::model::linestring<Point>;
using MultiLinestring = bg::model::multi_linestring<Linestring>;
using Segment = bg::model::segment<Point>;

Polygon box_polygon(double x0, double y0, double x1, double y1) {
  Polygon p;
  bg::append(p.outer(), Point(x0, y0));
  bg::append(p.outer(), Point(x0, y1));
  bg::append(p.outer(), Point(x1, y1));
  bg::append(p.outer(), Point(x1, y0));
  bg::append(p.outer(), Point(x0, y0));
  bg::correct(p);
  return p;
}

double length_of(const std::vector<Point>& points) {
  double sum = 0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) sum += bg::distance(points[i], points[i + 1]);
  return sum;
}

// --- the independent reference: Boost intersection, then the midpoint of every piece ------
// (TOOLCHAIN.md), with all vertices of every polygon and no tangent pruning.
double distance_to_rings(const Point& p, const Polygon& polygon) {
  double best = bg::distance(p, Linestring(polygon.outer().begin(), polygon.outer().end()));
  for (const auto& ring : polygon.inners())
    best = std::min(best, bg::distance(p, Linestring(ring.begin(), ring.end())));
  return best;
}

bool oracle_enters(const Point& a, const Point& b, const Polygon& polygon) {
  if (polygon.outer().empty()) return false;
  Linestring segment{a, b};
  MultiLinestring pieces;
  bg::intersection(segment, polygon, pieces);
  for (const Linestring& piece : pieces)
    for (std::size_t i = 0; i + 1 < piece.size(); ++i) {
      if (bg::distance(piece[i], piece[i + 1]) <= 1e-7) continue;
      const Point m((piece[i].x() + piece[i + 1].x()) / 2, (piece[i].y() + piece[i + 1].y()) / 2);
      if (bg::within(m, polygon) && distance_to_rings(m, polygon) > 1e-5) return true;
    }
  return false;
}

bool oracle_leaves(const Point& a, const Point& b, const Polygon& inclusion) {
  // Sample densely: a piece outside the inclusion of more than a few centimetres is found.
  const int n = 100;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const Point m(a.x() + t * (b.x() - a.x()), a.y() + t * (b.y() - a.y()));
    if (!bg::covered_by(m, inclusion) && distance_to_rings(m, inclusion) > 1e-5) return true;
  }
  return false;
}

bool oracle_free_segment(const Point& a, const Point& b, const std::vector<Polygon>& polygons,
                         const std::optional<Polygon>& inclusion) {
  for (const Polygon& p : polygons)
    if (oracle_enters(a, b, p)) return false;
  if (inclusion && oracle_leaves(a, b, *inclusion)) return false;
  return true;
}

// Dijkstra over start, goal and every vertex of every polygon, edges by the oracle.
double brute_force_length(const Point& s, const Point& g, const std::vector<Polygon>& polygons,
                          const std::optional<Polygon>& inclusion) {
  std::vector<Point> nodes{s, g};
  auto add = [&](const auto& ring) {
    for (std::size_t i = 0; i + 1 < ring.size(); ++i) nodes.push_back(ring[i]);
  };
  for (const Polygon& p : polygons) {
    add(p.outer());
    for (const auto& r : p.inners()) add(r);
  }
  if (inclusion) add(inclusion->outer());
  const std::size_t n = nodes.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<char> done(n, 0);
  dist[0] = 0;
  for (std::size_t round = 0; round < n; ++round) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && (u == n || dist[i] < dist[u])) u = i;
    if (u == n || !std::isfinite(dist[u])) break;
    done[u] = 1;
    if (u == 1) break;
    for (std::size_t v = 0; v < n; ++v) {
      if (done[v]) continue;
      const double d = dist[u] + bg::distance(nodes[u], nodes[v]);
      if (d < dist[v] && oracle_free_segment(nodes[u], nodes[v], polygons, inclusion)) dist[v] = d;
    }
  }
  return dist[1];
}

int winding(const std::vector<Point>& loop, const Point& p) {
  // Sum of signed angles, divided by 2 pi (a different formula from the router's crossing rule).
  double total = 0;
  for (std::size_t i = 0; i + 1 < loop.size(); ++i) {
    const double a1 = std::atan2(loop[i].y() - p.y(), loop[i].x() - p.x());
    const double a2 = std::atan2(loop[i + 1].y() - p.y(), loop[i + 1].x() - p.x());
    double d = a2 - a1;
    while (d > M_PI) d -= 2 * M_PI;
    while (d < -M_PI) d += 2 * M_PI;
    total += d;
  }
  return static_cast<int>(std::lround(total / (2 * M_PI)));
}

bool homotopic(const std::vector<Point>& a, const std::vector<Point>& b,
               const std::vector<Polygon>& polygons) {
  std::vector<Point> loop = a;
  loop.insert(loop.end(), b.rbegin(), b.rend());
  for (const Polygon& p : polygons) {
    if (p.outer().empty()) continue;
    Point inner;
    bg::point_on_surface(p, inner);
    if (winding(loop, inner) != 0) return false;
  }
  return true;
}

Router make(const Scene& scene, double margin_m = 0.0) {
  auto router = Router::build(scene, RouterOptions{.margin_m = margin_m});
  EXPECT_TRUE(router) << router.error().message;
  return std::move(*router);
}

// --- behaviour ---------------------------------------------------------------------------------
TEST(Router, NothingInTheWayIsTheStraightLine) {
  const Router router = make(Scene{});
  const RouteResult r = router.route(Point(0, 0), Point(30, 40));
  ASSERT_EQ(r.status, RouteStatus::found);
  ASSERT_EQ(r.routes.size(), 1u);
  EXPECT_EQ(r.routes[0].points.size(), 2u);
  EXPECT_DOUBLE_EQ(r.routes[0].length_m, 50.0);
}

TEST(Router, GoesAroundASquareByTheNearerCorners) {
  Scene scene;
  scene.keep_outs.push_back({"block", box_polygon(40, -10, 60, 30)});
  const Router router = make(scene);
  const RouteResult r = router.route(Point(0, 0), Point(100, 0));
  ASSERT_EQ(r.status, RouteStatus::found);
  // Below: (0,0) → (40,-10) → (60,-10) → (100,0): 2 * sqrt(40^2 + 10^2) + 20.
  EXPECT_NEAR(r.routes[0].length_m, 2 * std::hypot(40.0, 10.0) + 20.0, 1e-9);
  ASSERT_EQ(r.routes[0].points.size(), 4u);
  EXPECT_DOUBLE_EQ(r.routes[0].points[1].y(), -10.0);
  EXPECT_EQ(r.routes[0].wrapped, std::vector<std::size_t>{0});
}

TEST(Router, TheMarginGrowsTheKeepOutAndKeepsTheClearance) {
  Scene scene;
  const Polygon block = box_polygon(40, -10, 60, 30);
  scene.keep_outs.push_back({"block", block});
  const Router router = make(scene, 5.0);
  const RouteResult r = router.route(Point(0, 0), Point(100, 0));
  ASSERT_EQ(r.status, RouteStatus::found);
  // About the square grown by 5 m (corners rounded, sides 2 % farther): a little longer than
  // going round the grown box's corners (35,-15), (65,-15), which the rounding cuts.
  const double around_box = 2 * std::hypot(35.0, 15.0) + 30.0;
  EXPECT_GT(r.routes[0].length_m, 2 * std::hypot(40.0, 10.0) + 20.0);
  EXPECT_LT(r.routes[0].length_m, around_box + 1.0);
  const Linestring line(r.routes[0].points.begin(), r.routes[0].points.end());
  EXPECT_GE(bg::distance(line, block), 5.0 - 1e-6);
}

TEST(Router, AlternativesPassTheObstacleOnTheOtherSide) {
  Scene scene;
  scene.keep_outs.push_back({"block", box_polygon(40, -20, 60, 20)});
  const Router router = make(scene);
  const RouteResult r = router.route(Point(0, 0), Point(100, 0), 3);
  ASSERT_EQ(r.status, RouteStatus::found);
  ASSERT_EQ(r.routes.size(), 2u);  // one obstacle: exactly two ways around
  EXPECT_NEAR(r.routes[0].length_m, r.routes[1].length_m, 1e-9);
  EXPECT_LT(r.routes[0].points[1].y() * r.routes[1].points[1].y(), 0.0);
  EXPECT_FALSE(homotopic(r.routes[0].points, r.routes[1].points, router.grown_keep_outs()));
}

TEST(Router, AlternativesPassANearlyAxisAlignedBoxOnTheOtherSide) {
  // The ENU projection of a 0.001 x 0.0004 degree box at 37 N (the `haven route` CLI case): its
  // edges are micro-radians off the axes. Boost's point_on_surface put the "interior" point of
  // such a polygon on its boundary, which switched the homotopy test off and dropped the way
  // around the other side.
  Polygon box;
  for (auto [x, y] :
       std::vector<std::pair<double, double>>{{-44.505952431015999, -22.195411202791483},
                                              {44.505952430872725, -22.19541120300795},
                                              {44.505719296534927, 22.195645689437349},
                                              {-44.505719296400073, 22.195645689252089},
                                              {-44.505952431015999, -22.195411202791483}})
    bg::append(box.outer(), Point(x, y));
  bg::correct(box);
  Scene scene;
  scene.keep_outs.push_back({"block", box});
  for (const double margin : {0.0, 5.0}) {
    const Router router = make(scene, margin);
    const RouteResult r = router.route(Point(0, -110.98), Point(0, 110.98), 1);
    ASSERT_EQ(r.status, RouteStatus::found);
    ASSERT_EQ(r.routes.size(), 2u) << "margin " << margin;
    EXPECT_LT(r.routes[0].points[1].x() * r.routes[1].points[1].x(), 0.0);
    EXPECT_NEAR(r.routes[0].length_m, r.routes[1].length_m, 1e-3);
    EXPECT_FALSE(homotopic(r.routes[0].points, r.routes[1].points, router.grown_keep_outs()));
  }
}

TEST(Router, AGoalInsideAKeepOutHasNoRouteAndTheReasonNamesIt) {
  Scene scene;
  scene.keep_outs.push_back({"uss-a/volume-7", box_polygon(40, -20, 60, 20)});
  const Router router = make(scene, 2.0);
  const RouteResult r = router.route(Point(0, 0), Point(61, 0));  // inside the grown margin
  EXPECT_EQ(r.status, RouteStatus::goal_blocked);
  EXPECT_THAT(r.reason, HasSubstr("uss-a/volume-7"));
  EXPECT_TRUE(r.routes.empty());
}

TEST(Router, AStartInsideAKeepOutLeavesByTheShortestWayOut) {
  Scene scene;
  scene.keep_outs.push_back({"others", box_polygon(0, 0, 100, 50)});
  const Router router = make(scene);
  const RouteResult r = router.route(Point(30, 45), Point(30, 80));
  ASSERT_EQ(r.status, RouteStatus::found);
  const Route& route = r.routes[0];
  EXPECT_TRUE(route.exit_leg);
  EXPECT_EQ(route.exited, std::vector<std::string>{"others"});
  ASSERT_GE(route.points.size(), 2u);
  EXPECT_DOUBLE_EQ(route.points[1].x(), 30.0);
  EXPECT_DOUBLE_EQ(route.points[1].y(), 50.0);  // straight up: 5 m out
  EXPECT_NEAR(route.length_m, 35.0, 1e-9);

  auto strict =
      Router::build(scene, RouterOptions{.margin_m = 0, .start_policy = StartPolicy::reject});
  ASSERT_TRUE(strict);
  const RouteResult rejected = strict->route(Point(30, 45), Point(30, 80));
  EXPECT_EQ(rejected.status, RouteStatus::start_blocked);
  EXPECT_THAT(rejected.reason, HasSubstr("others"));
}

TEST(Router, AnEnclosedStartHasNoPath) {
  // A ring-shaped keep-out (a hole in the middle) around the start.
  Polygon ring = box_polygon(-50, -50, 50, 50);
  Polygon hole = box_polygon(-10, -10, 10, 10);
  ring.inners().push_back(hole.outer());
  bg::correct(ring);
  Scene scene;
  scene.keep_outs.push_back({"ring", ring});
  const Router router = make(scene);
  const RouteResult r = router.route(Point(0, 0), Point(100, 0));
  EXPECT_EQ(r.status, RouteStatus::no_path);
  EXPECT_FALSE(r.reason.empty());
  // Inside the hole the router still routes.
  const RouteResult inside = router.route(Point(-5, -5), Point(5, 5));
  EXPECT_EQ(inside.status, RouteStatus::found);
}

// Four overlapping walls around (40..60, 40..60), the west one with a gap of `gap_m` (0: closed).
Scene walled_pocket(double gap_m) {
  Scene scene;
  scene.keep_outs.push_back({"south", box_polygon(30, 30, 70, 40)});
  scene.keep_outs.push_back({"north", box_polygon(30, 60, 70, 70)});
  scene.keep_outs.push_back({"east", box_polygon(60, 30, 70, 70)});
  if (gap_m > 0) {
    scene.keep_outs.push_back({"west-lower", box_polygon(30, 30, 40, 50 - gap_m / 2)});
    scene.keep_outs.push_back({"west-upper", box_polygon(30, 50 + gap_m / 2, 40, 70)});
  } else {
    scene.keep_outs.push_back({"west", box_polygon(30, 30, 40, 70)});
  }
  return scene;
}

TEST(Router, AGoalInAClosedPocketIsKnownUnreachableAfterTheFirstSearch) {
  Scene scene = walled_pocket(0);
  scene.keep_outs.push_back({"inner", box_polygon(48, 48, 52, 52)});  // vertices in the pocket
  const Router router = make(scene, 1.0);
  const Point goal(45, 55);
  RouteQuery first = router.query(Point(0, 0), goal, 2);
  EXPECT_EQ(first.status(), RouteStatus::no_path);
  EXPECT_EQ(first.searches(), 1u);
  // Asked again from elsewhere outside: no path, and no search.
  RouteQuery again = router.query(Point(100, 20), goal, 2);
  EXPECT_EQ(again.status(), RouteStatus::no_path);
  EXPECT_EQ(again.searches(), 0u);
  EXPECT_FALSE(again.reason().empty());
  // From inside the pocket, behind the inner keep-out: routed around it as before.
  RouteQuery inside = router.query(Point(55, 45), goal, 2);
  EXPECT_EQ(inside.status(), RouteStatus::found);
  EXPECT_EQ(inside.searches(), 1u);
  // A wall with a gap is no pocket: every query searches.
  const Router open = make(walled_pocket(6), 1.0);
  EXPECT_EQ(open.query(Point(0, 0), goal, 2).status(), RouteStatus::found);
  EXPECT_EQ(open.query(Point(100, 20), goal, 2).status(), RouteStatus::found);
}

TEST(Router, StaysInsideTheInclusionArea) {
  // An L-shaped operating area; the straight line would cut the corner outside it.
  Polygon l_shape;
  for (auto [x, y] : std::vector<std::pair<double, double>>{
           {0, 0}, {0, 100}, {20, 100}, {20, 20}, {100, 20}, {100, 0}, {0, 0}})
    bg::append(l_shape.outer(), Point(x, y));
  bg::correct(l_shape);
  Scene scene;
  scene.inclusion = l_shape;
  const Router router = make(scene);
  const RouteResult r = router.route(Point(10, 90), Point(90, 10));
  ASSERT_EQ(r.status, RouteStatus::found);
  EXPECT_NEAR(r.routes[0].length_m, 2 * std::hypot(10.0, 70.0), 1e-9);  // via the corner (20,20)
  EXPECT_FALSE(oracle_leaves(r.routes[0].points[0], r.routes[0].points[1], l_shape));
  const RouteResult out = router.route(Point(10, 90), Point(90, 90));
  EXPECT_EQ(out.status, RouteStatus::goal_blocked);
  EXPECT_THAT(out.reason, HasSubstr("inclusion"));
}

TEST(Router, OverlappingKeepOutsAreAvoidedTogether) {
  Scene scene;
  scene.keep_outs.push_back({"a", box_polygon(40, -30, 60, 10)});
  scene.keep_outs.push_back({"b", box_polygon(50, -10, 70, 30)});
  const Router router = make(scene, 1.0);
  const RouteResult r = router.route(Point(0, 0), Point(110, 0));
  ASSERT_EQ(r.status, RouteStatus::found);
  for (std::size_t i = 0; i + 1 < r.routes[0].points.size(); ++i)
    for (const Polygon& p : router.grown_keep_outs())
      EXPECT_FALSE(oracle_enters(r.routes[0].points[i], r.routes[0].points[i + 1], p));
  EXPECT_NEAR(
      r.routes[0].length_m,
      brute_force_length(Point(0, 0), Point(110, 0), router.grown_keep_outs(), std::nullopt), 1e-6);
}

TEST(Router, DegenerateKeepOutsAreAnOutlineWithAMarginAndNothingWithout) {
  Polygon line;  // a zero-area "polygon": a wall from (50,-20) to (50,20)
  for (auto [x, y] :
       std::vector<std::pair<double, double>>{{50, -20}, {50, 20}, {50, 0}, {50, -20}})
    bg::append(line.outer(), Point(x, y));
  Scene scene;
  scene.keep_outs.push_back({"wall", line});
  const Router with_margin = make(scene, 2.0);
  const RouteResult r = with_margin.route(Point(0, 0), Point(100, 0));
  ASSERT_EQ(r.status, RouteStatus::found);
  // The wall's rectangle reaches 2 m beyond each end and 2 m to each side.
  EXPECT_NEAR(r.routes[0].length_m, 2 * std::hypot(48.0, 22.0) + 4.0, 1e-6);
  const Router no_margin = make(scene, 0.0);
  EXPECT_NEAR(no_margin.route(Point(0, 0), Point(100, 0)).routes[0].length_m, 100.0, 1e-9);
}

TEST(Router, SelfIntersectingKeepOutsBecomeTheirHull) {
  Polygon bowtie;
  for (auto [x, y] :
       std::vector<std::pair<double, double>>{{40, -20}, {60, 20}, {60, -20}, {40, 20}, {40, -20}})
    bg::append(bowtie.outer(), Point(x, y));
  Scene scene;
  scene.keep_outs.push_back({"bowtie", bowtie});
  const Router router = make(scene);
  const RouteResult r = router.route(Point(0, 0), Point(100, 0));
  ASSERT_EQ(r.status, RouteStatus::found);
  EXPECT_NEAR(r.routes[0].length_m, 2 * std::hypot(40.0, 20.0) + 20.0, 1e-9);
}

TEST(Router, NonFiniteInputIsRejectedNotRouted) {
  Scene scene;
  scene.keep_outs.push_back({"nan", box_polygon(0, 0, std::nan(""), 1)});
  EXPECT_FALSE(Router::build(scene));
  EXPECT_FALSE(Router::build(Scene{}, RouterOptions{.margin_m = -1}));
  EXPECT_FALSE(
      Router::build(Scene{}, RouterOptions{.margin_m = std::numeric_limits<double>::infinity()}));
  const Router router = make(Scene{});
  EXPECT_EQ(router.route(Point(std::nan(""), 0), Point(1, 1)).status, RouteStatus::invalid_input);
  EXPECT_EQ(router.route(Point(0, 0), Point(1, std::numeric_limits<double>::infinity())).status,
            RouteStatus::invalid_input);
}

TEST(Router, TheSameQueryGivesTheSameRoutes) {
  Scene scene;
  for (int i = 0; i < 6; ++i)
    scene.keep_outs.push_back(
        {"k" + std::to_string(i),
         box_polygon(20 * i, (i % 2) * 10 - 20, 20 * i + 10, (i % 2) * 10 + 5)});
  const Router router = make(scene, 1.5);
  const RouteResult a = router.route(Point(-10, 0), Point(130, 3), 3);
  const RouteResult b = router.route(Point(-10, 0), Point(130, 3), 3);
  ASSERT_EQ(a.routes.size(), b.routes.size());
  for (std::size_t i = 0; i < a.routes.size(); ++i) {
    ASSERT_EQ(a.routes[i].points.size(), b.routes[i].points.size());
    for (std::size_t k = 0; k < a.routes[i].points.size(); ++k) {
      EXPECT_EQ(a.routes[i].points[k].x(), b.routes[i].points[k].x());
      EXPECT_EQ(a.routes[i].points[k].y(), b.routes[i].points[k].y());
    }
  }
}

TEST(Router, SegmentPredicateHandlesTouchingAndCollinearCases) {
  const Polygon sq = box_polygon(0, 0, 10, 10);
  EXPECT_FALSE(segment_enters_interior(Point(-5, 0), Point(15, 0), sq));   // along an edge
  EXPECT_FALSE(segment_enters_interior(Point(-5, -5), Point(0, 0), sq));   // ends at a corner
  EXPECT_FALSE(segment_enters_interior(Point(-5, 5), Point(5, 15), sq));   // touches a corner
  EXPECT_TRUE(segment_enters_interior(Point(0, 0), Point(10, 10), sq));    // the diagonal
  EXPECT_TRUE(segment_enters_interior(Point(5, 5), Point(6, 6), sq));      // all inside
  EXPECT_TRUE(segment_enters_interior(Point(-1, 5), Point(0.5, 5), sq));   // just in
  EXPECT_FALSE(segment_enters_interior(Point(0, 20), Point(10, 20), sq));  // away
  EXPECT_TRUE(strictly_inside(Point(5, 5), sq));
  EXPECT_FALSE(strictly_inside(Point(10, 5), sq));
}

// --- against the brute force on random scenes ---------------------------------------------------
Polygon random_star(double cx, double cy, double r, bool convex) {
  const int k = *rc::gen::inRange(3, 7);
  std::vector<double> angles;
  for (int i = 0; i < k; ++i) angles.push_back(*rc::gen::inRange(0, 3600) / 3600.0 * 2 * M_PI);
  std::sort(angles.begin(), angles.end());
  angles.erase(std::unique(angles.begin(), angles.end()), angles.end());
  Polygon p;
  for (double a : angles) {
    const double rr = convex ? r : r * (*rc::gen::inRange(3, 11) / 10.0);
    bg::append(p.outer(), Point(cx + rr * std::cos(a), cy + rr * std::sin(a)));
  }
  if (!p.outer().empty()) bg::append(p.outer(), p.outer().front());
  bg::correct(p);
  return p;
}

bool same_points(const std::vector<Route>& a, const std::vector<Route>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].points.size() != b[i].points.size()) return false;
    for (std::size_t k = 0; k < a[i].points.size(); ++k)
      if (a[i].points[k].x() != b[i].points[k].x() || a[i].points[k].y() != b[i].points[k].y())
        return false;
  }
  return true;
}

// A random point of [lo, hi)^2 in steps of 1 / per_unit that no grown keep-out of the router
// holds strictly inside and its grown inclusion covers; nullopt after 30 tries.
std::optional<Point> random_free_point(const Router& router, int lo, int hi, int per_unit) {
  const auto& inclusion = router.grown_inclusion();
  auto blocked = [&](const Point& p) {
    for (const Polygon& poly : router.grown_keep_outs())
      if (!poly.outer().empty() && bg::within(p, poly)) return true;
    return inclusion && !bg::covered_by(p, *inclusion);
  };
  for (int attempt = 0; attempt < 30; ++attempt) {
    const Point p(*rc::gen::inRange(lo * per_unit, hi * per_unit) / static_cast<double>(per_unit),
                  *rc::gen::inRange(lo * per_unit, hi * per_unit) / static_cast<double>(per_unit));
    if (!blocked(p)) return p;
  }
  return std::nullopt;
}

RC_GTEST_PROP(Router, MatchesTheBruteForceShortestPathOnRandomScenes, ()) {
  Scene scene;
  const int n = *rc::gen::inRange(1, 4);
  for (int i = 0; i < n; ++i) {
    const double cx = *rc::gen::inRange(10, 90), cy = *rc::gen::inRange(10, 90);
    const double r = *rc::gen::inRange(5, 25);
    scene.keep_outs.push_back(
        {"k" + std::to_string(i), random_star(cx, cy, r, *rc::gen::arbitrary<bool>())});
  }
  if (*rc::gen::inRange(0, 3) == 0) {
    Polygon area;  // a jittered octagon around the scene
    for (int i = 0; i < 8; ++i) {
      const double a = (i * 45 + *rc::gen::inRange(-15, 15)) * M_PI / 180.0;
      const double r = *rc::gen::inRange(65, 85);
      bg::append(area.outer(), Point(50 + r * std::cos(a), 50 + r * std::sin(a)));
    }
    bg::append(area.outer(), area.outer().front());
    bg::correct(area);
    scene.inclusion = area;
  }
  const double margin = *rc::gen::inRange(0, 3) == 0 ? 0.0 : *rc::gen::inRange(0, 40) / 10.0;
  auto built = Router::build(scene, RouterOptions{.margin_m = margin});
  RC_ASSERT(built.has_value());
  const Router& router = *built;
  const auto& grown = router.grown_keep_outs();
  const auto& inclusion = router.grown_inclusion();
  // Free start and goal (the blocked cases have their own tests).
  auto free_point = [&] { return random_free_point(router, -10, 110, 1); };
  const auto s_free = free_point();
  const auto g_free = free_point();
  if (!s_free || !g_free) return;
  const Point s = *s_free, g = *g_free;
  const RouteResult r = router.route(s, g, 2);
  const double brute = brute_force_length(s, g, grown, inclusion);
  RC_ASSERT((r.status == RouteStatus::found) == std::isfinite(brute));
  if (r.status != RouteStatus::found) return;
  RC_ASSERT(std::abs(r.routes[0].length_m - brute) <= 1e-6 * (1.0 + brute));
  for (const Route& route : r.routes) {
    RC_ASSERT(std::abs(route.length_m - length_of(route.points)) <= 1e-9 * (1 + route.length_m));
    RC_ASSERT(route.length_m >= r.routes[0].length_m - 1e-9);
    for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
      RC_ASSERT(oracle_free_segment(route.points[i], route.points[i + 1], grown, inclusion));
    // Clearance from the original polygons is at least the margin.
    const Linestring line(route.points.begin(), route.points.end());
    for (const KeepOut& k : scene.keep_outs) RC_ASSERT(bg::distance(line, k.area) >= margin - 1e-6);
  }
  for (std::size_t i = 0; i < r.routes.size(); ++i)
    for (std::size_t j = i + 1; j < r.routes.size(); ++j)
      RC_ASSERT(!homotopic(r.routes[i].points, r.routes[j].points, grown));

  // What a router keeps between queries (facts about vertex-to-vertex segments, the vertices'
  // distances to a goal asked for before) never changes an answer: a router of the same scene
  // that has answered other queries first — to other goals and to this one from elsewhere —
  // gives the same routes, bit for bit; and so does the lazy query, one route at a time.
  auto warm = Router::build(scene, RouterOptions{.margin_m = margin});
  RC_ASSERT(warm.has_value());
  for (int k = 0; k < 3; ++k) {
    const auto a = free_point(), b = free_point();
    if (a && b) (void)warm->route(*a, *b, 2);
    if (a) (void)warm->route(*a, g, 2);
  }
  (void)warm->route(g, s, 2);
  const RouteResult again = warm->route(s, g, 2);
  RC_ASSERT(again.status == r.status);
  RC_ASSERT(same_points(again.routes, r.routes));
  RouteQuery query = router.query(s, g, 2);
  std::vector<Route> lazy;
  while (auto next = query.next()) lazy.push_back(std::move(*next));
  RC_ASSERT(same_points(lazy, r.routes));
  // Tangents tested as the search goes (what a large scene does) instead of the build's table.
  auto untabled =
      Router::build(scene, RouterOptions{.margin_m = margin, .bitangent_matrix_max_candidates = 0});
  RC_ASSERT(untabled.has_value());
  RC_ASSERT(same_points(untabled->route(s, g, 2).routes, r.routes));
}

// What a router learns from a query that found no path (the goal's pocket) never changes an
// answer: on scenes of walls around a pocket (closed or with a gap, margins that close small
// gaps, keep-outs inside and outside), a router that answered queries to the goal from other
// starts first gives, for every start, the status and routes of a router that did not, and finds
// a route exactly when the brute-force reference does.
RC_GTEST_PROP(Router, WhatANoPathQueryTeachesNeverChangesAnAnswer, ()) {
  const double gap = *rc::gen::inRange(0, 3) == 0 ? 0.0 : *rc::gen::inRange(1, 80) / 10.0;
  Scene scene = walled_pocket(gap);
  const int inner = *rc::gen::inRange(0, 3);
  for (int i = 0; i < inner; ++i) {
    const double cx = *rc::gen::inRange(43, 58), cy = *rc::gen::inRange(43, 58);
    scene.keep_outs.push_back(
        {"inner" + std::to_string(i), random_star(cx, cy, *rc::gen::inRange(1, 5), true)});
  }
  if (*rc::gen::arbitrary<bool>())
    scene.keep_outs.push_back(
        {"outer", random_star(*rc::gen::inRange(75, 95), *rc::gen::inRange(5, 95), 4, false)});
  // Round joins of 8 points keep the brute-force reference's graph small.
  const RouterOptions options{
      .margin_m = *rc::gen::arbitrary<bool>() ? 0.0 : *rc::gen::inRange(1, 30) / 10.0,
      .points_per_circle = 8};
  auto warm = Router::build(scene, options);
  RC_ASSERT(warm.has_value());
  const auto& grown = warm->grown_keep_outs();
  auto free_point = [&](int lo, int hi) { return random_free_point(*warm, lo, hi, 10); };
  const auto goal = *rc::gen::arbitrary<bool>() ? free_point(40, 60) : free_point(-10, 110);
  RC_PRE(goal.has_value());
  int unsearched = 0;
  for (int k = 0; k < 4; ++k) {
    const auto s = k % 2 == 0 ? free_point(-10, 110) : free_point(40, 60);
    if (!s) continue;
    auto cold = Router::build(scene, options);
    RC_ASSERT(cold.has_value());
    const RouteResult expected = cold->route(*s, *goal, 2);
    RouteQuery query = warm->query(*s, *goal, 2);
    if (query.searches() == 0) ++unsearched;
    RC_ASSERT(query.status() == expected.status);
    std::vector<Route> routes;
    while (auto r = query.next()) routes.push_back(std::move(*r));
    RC_ASSERT(same_points(routes, expected.routes));
    RC_ASSERT((expected.status == RouteStatus::found) ==
              std::isfinite(brute_force_length(*s, *goal, grown, std::nullopt)));
  }
  RC_CLASSIFY(unsearched > 0, "answered from the pocket");
}

RC_GTEST_PROP(Router, AStartInsideAlwaysLeavesStraightToTheNearestFreeBoundaryPoint, ()) {
  Scene scene;
  const double x0 = *rc::gen::inRange(0, 50), y0 = *rc::gen::inRange(0, 50);
  const double w = *rc::gen::inRange(5, 40), h = *rc::gen::inRange(5, 40);
  scene.keep_outs.push_back({"box", box_polygon(x0, y0, x0 + w, y0 + h)});
  const Router router = make(scene, *rc::gen::inRange(0, 5));
  const Polygon& grown = router.grown_keep_outs()[0];
  Box b(Point(0, 0), Point(0, 0));
  bg::envelope(grown, b);
  const Point s(b.min_corner().x() +
                    (b.max_corner().x() - b.min_corner().x()) * *rc::gen::inRange(1, 99) / 100.0,
                b.min_corner().y() +
                    (b.max_corner().y() - b.min_corner().y()) * *rc::gen::inRange(1, 99) / 100.0);
  RC_PRE(strictly_inside(s, grown));
  const RouteResult r = router.route(s, Point(200, 200));
  RC_ASSERT(r.status == RouteStatus::found);
  const Route& route = r.routes[0];
  RC_ASSERT(route.exit_leg);
  const double exit_d = bg::distance(route.points[0], route.points[1]);
  const Linestring outline(grown.outer().begin(), grown.outer().end());
  RC_ASSERT(std::abs(exit_d - bg::distance(s, outline)) <= 1e-9);
}

// --- one convex obstacle across the line: the alternative passes it on the other side ---------
// A convex polygon (clockwise ring): k points at sorted random angles on a circle, or a rectangle
// turned by an angle that is often tiny (a latitude/longitude box after the ENU projection).
Polygon random_convex(double r) {
  Polygon p;
  if (*rc::gen::arbitrary<bool>()) {
    const double w = r * *rc::gen::inRange(2, 11) / 10.0, h = r * *rc::gen::inRange(2, 11) / 10.0;
    const double turn = *rc::gen::arbitrary<bool>() ? *rc::gen::inRange(-1000, 1000) * 1e-8
                                                    : *rc::gen::inRange(0, 3600) * M_PI / 1800.0;
    for (auto [x, y] : std::vector<std::pair<double, double>>{{-w, -h}, {-w, h}, {w, h}, {w, -h}})
      bg::append(p.outer(), Point(x * std::cos(turn) - y * std::sin(turn),
                                  x * std::sin(turn) + y * std::cos(turn)));
  } else {
    const int k = *rc::gen::inRange(3, 12);
    std::vector<int> tenths;
    for (int i = 0; i < k; ++i) tenths.push_back(*rc::gen::inRange(0, 3600));
    std::sort(tenths.begin(), tenths.end());
    tenths.erase(std::unique(tenths.begin(), tenths.end()), tenths.end());
    for (int a : tenths)
      bg::append(p.outer(),
                 Point(r * std::cos(a * M_PI / 1800.0), r * std::sin(a * M_PI / 1800.0)));
  }
  if (!p.outer().empty()) bg::append(p.outer(), p.outer().front());
  bg::correct(p);
  return p;
}

// Plain Cyrus-Beck clipping: does segment pq meet the interior of the convex polygon shrunk by
// eps? (Shares nothing with the router's crossing-parameter predicate or with Boost.)
bool plain_enters_convex(const Point& p, const Point& q, const Polygon& convex, double eps) {
  const auto& ring = convex.outer();  // clockwise: the interior is on the right of each edge
  double lo = 0.0, hi = 1.0;
  const double dx = q.x() - p.x(), dy = q.y() - p.y();
  for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
    const double ex = ring[i + 1].x() - ring[i].x(), ey = ring[i + 1].y() - ring[i].y();
    const double len = std::hypot(ex, ey);
    if (len == 0) continue;
    // Inside the shrunk half-plane: f0 + t * df < 0.
    const double f0 = (ex * (p.y() - ring[i].y()) - ey * (p.x() - ring[i].x())) / len + eps;
    const double df = (ex * dy - ey * dx) / len;
    if (df == 0) {
      if (f0 >= 0) return false;
      continue;
    }
    const double t = -f0 / df;
    if (df > 0)
      hi = std::min(hi, t);
    else
      lo = std::max(lo, t);
  }
  return lo < hi;
}

// Which side of the chord s -> g a route runs on: +1 left, -1 right, 0 when it crosses the chord
// or runs along it. Tolerance: a micrometre per 100 m.
int side_of_chord(const std::vector<Point>& route, const Point& s, const Point& g) {
  const double gx = g.x() - s.x(), gy = g.y() - s.y();
  const double len = std::hypot(gx, gy);
  bool left = false, right = false;
  for (const Point& p : route) {
    const double d = (gx * (p.y() - s.y()) - gy * (p.x() - s.x())) / len;  // signed distance
    if (d > 1e-6) left = true;
    if (d < -1e-6) right = true;
  }
  return left == right ? 0 : left ? 1 : -1;
}

// The homotopy test needs a point strictly inside every keep-out, for any shape, turned by any
// angle (Boost's point_on_surface gave one on the edge of a slightly turned box).
RC_GTEST_PROP(Router, InteriorPointsAreStrictlyInside, ()) {
  const bool star = *rc::gen::arbitrary<bool>();
  const Polygon polygon = star ? random_star(0, 0, *rc::gen::inRange(1, 50), false)
                               : random_convex(*rc::gen::inRange(1, 50));
  RC_PRE(std::abs(bg::area(polygon)) > 1e-3 && bg::is_valid(polygon));
  const auto inner = detail::interior_point(polygon);
  RC_ASSERT(inner.has_value());
  RC_ASSERT(bg::within(*inner, polygon));
  RC_ASSERT(distance_to_rings(*inner, polygon) > 1e-6);
}

RC_GTEST_PROP(Router, WithOneConvexObstacleInTheWayTheSecondRoutePassesItOnTheOtherSide, ()) {
  const double r = *rc::gen::inRange(5, 41);
  const Polygon obstacle = random_convex(r);
  RC_PRE(std::abs(bg::area(obstacle)) > 1.0);
  const double margin = *rc::gen::inRange(0, 3) == 0 ? 0.0 : *rc::gen::inRange(0, 51) / 10.0;
  Scene scene;
  scene.keep_outs.push_back({"obstacle", obstacle});
  auto built = Router::build(scene, RouterOptions{.margin_m = margin});
  RC_ASSERT(built.has_value());
  const Router& router = *built;

  // The chord s -> g passes near the vertex mean (inside a convex polygon), far enough from the
  // obstacle at both ends to be outside its grown shape.
  Point c(0, 0);
  const auto& ring = obstacle.outer();
  for (std::size_t i = 0; i + 1 < ring.size(); ++i)
    c = Point(c.x() + ring[i].x() / (ring.size() - 1), c.y() + ring[i].y() / (ring.size() - 1));
  const double clearance =
      bg::distance(c, Linestring(obstacle.outer().begin(), obstacle.outer().end()));
  const double heading = *rc::gen::inRange(0, 3600) * M_PI / 1800.0;
  const double ux = std::cos(heading), uy = std::sin(heading);
  const double offset = clearance * *rc::gen::inRange(-50, 51) / 100.0;
  const double reach = 2 * r + 1.1 * margin + *rc::gen::inRange(1, 61);
  const Point mid(c.x() - uy * offset, c.y() + ux * offset);
  const Point s(mid.x() - reach * ux, mid.y() - reach * uy);
  const Point g(mid.x() + reach * ux, mid.y() + reach * uy);
  RC_PRE(plain_enters_convex(s, g, obstacle, 1e-6));

  const std::size_t k = *rc::gen::inRange<std::size_t>(2, 5);
  const RouteResult result = router.route(s, g, k);
  RC_ASSERT(result.status == RouteStatus::found);
  // One convex obstacle: exactly two ways around it (a path winding round it more is longer
  // than either and never a shortest path in its class through the visibility graph).
  RC_ASSERT(result.routes.size() == 2u);
  const int side0 = side_of_chord(result.routes[0].points, s, g);
  const int side1 = side_of_chord(result.routes[1].points, s, g);
  RC_ASSERT(side0 != 0);
  RC_ASSERT(side1 == -side0);
  RC_ASSERT(result.routes[1].length_m >= result.routes[0].length_m - 1e-9);
  for (const Route& route : result.routes)
    for (std::size_t i = 0; i + 1 < route.points.size(); ++i) {
      const Point& a = route.points[i];
      const Point& b = route.points[i + 1];
      RC_ASSERT(!plain_enters_convex(a, b, obstacle, 1e-6));
      RC_ASSERT(!oracle_enters(a, b, router.grown_keep_outs()[0]));
      RC_ASSERT(bg::distance(Segment(a, b), obstacle) >= margin - 1e-6);
    }
}

}  // namespace
}  // namespace haven::routing
