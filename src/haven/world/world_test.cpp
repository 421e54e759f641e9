#include "haven/world/world.hpp"

#include <algorithm>
#include <cmath>

#include <boost/geometry.hpp>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::world {
namespace {

namespace bg = boost::geometry;
using core::Altitude;
using core::AltitudeReference;
using core::LatLon;

constexpr LatLon kOrigin{37.4100, -122.0600};

WorldData base() {
  WorldData d;
  d.origin = kOrigin;
  d.terrain.flat_elevation_amsl_m = 10.0;
  d.datum.geoid_offset_m = -32.0;
  d.datum.home_amsl_m = 10.0;
  return d;
}

// A square in the local frame, metres from the origin, given counter-clockwise.
Footprint square(const core::LocalFrame& f, double x0, double y0, double x1, double y1,
                 bool clockwise = false) {
  Footprint fp;
  fp.shape = Shape::polygon;
  fp.ring = {f.to_latlon(x0, y0), f.to_latlon(x1, y0), f.to_latlon(x1, y1), f.to_latlon(x0, y1)};
  if (clockwise) std::reverse(fp.ring.begin(), fp.ring.end());
  return fp;
}

AirspaceVolume volume(std::string id, Footprint fp, double lo_amsl, double hi_amsl,
                      TimeWindow w = {}) {
  AirspaceVolume v;
  v.id = std::move(id);
  v.footprint = std::move(fp);
  v.band.lower = {lo_amsl, AltitudeReference::amsl};
  v.band.upper = {hi_amsl, AltitudeReference::amsl};
  v.window = w;
  return v;
}

TEST(World, AcceptsEitherWindingAndNormalises) {
  const core::LocalFrame f(kOrigin);
  for (bool cw : {false, true}) {
    WorldData d = base();
    d.volumes.push_back(volume("v", square(f, 0, 0, 100, 100, cw), 0, 100));
    auto w = World::build(d);
    ASSERT_TRUE(w.has_value()) << w.error().details.format_all();
    EXPECT_GT(bg::area(w->volumes()[0].footprint.enu_polygon), 9900.0);
    EXPECT_EQ(w->volumes_at({Point2(50, 50), 50, 0}).size(), 1u);
    EXPECT_TRUE(w->volumes_at({Point2(150, 50), 50, 0}).empty());
  }
}

TEST(World, ReportsEveryProblemLocated) {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  // Self-intersecting bow tie.
  Footprint bow;
  bow.ring = {f.to_latlon(0, 0), f.to_latlon(100, 100), f.to_latlon(100, 0), f.to_latlon(0, 100)};
  auto v1 = volume("bow", bow, 0, 100);
  v1.source = {"a.geojson", 3, 5};
  d.volumes.push_back(v1);
  auto v2 = volume("upside", square(f, 0, 0, 10, 10), 100, 50);
  v2.source = {"a.geojson", 9, 5};
  d.volumes.push_back(v2);
  auto v3 = volume("late", square(f, 0, 0, 10, 10), 0, 50, TimeWindow{100, 50});
  d.volumes.push_back(v3);
  FlightPlan plan;
  plan.name = "m";
  PlanWaypoint by_name;
  by_name.name = "alpa";
  by_name.has_position = false;
  by_name.source = {"m.yaml", 4, 7};
  plan.waypoints.push_back(by_name);
  d.plans.push_back(plan);
  d.waypoints.push_back({"alpha", f.to_latlon(1, 1), {4, AltitudeReference::agl}, {}, {}, 0});
  auto w = World::build(d);
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().kind, core::ErrorKind::invalid);
  const std::string all = w.error().details.format_all();
  EXPECT_NE(all.find("a.geojson:3:5: error: volume 'bow': the polygon is not valid"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("a.geojson:9:5: error: volume 'upside': lower limit"), std::string::npos)
      << all;
  EXPECT_NE(all.find("ends (50) before it starts (100)"), std::string::npos) << all;
  EXPECT_NE(all.find("m.yaml:4:7: error: unknown waypoint name 'alpa' (did you mean 'alpha'?)"),
            std::string::npos)
      << all;
}

TEST(World, AboveHomeWithoutHomeIsAnError) {
  WorldData d = base();
  d.datum.home_amsl_m.reset();
  d.waypoints.push_back({"a", kOrigin, {4, AltitudeReference::above_home}, {"w", 2, 1}, {}, 0});
  auto w = World::build(d);
  ASSERT_FALSE(w.has_value());
  EXPECT_NE(w.error().details.format_all().find("w:2:1: error: waypoint 'a'"), std::string::npos);
}

TEST(World, ResolvesWaypointNamesAndHeights) {
  WorldData d = base();
  d.waypoints.push_back({"alpha", {37.4110, -122.0600}, {4, AltitudeReference::agl}, {}, {}, 0});
  FlightPlan plan;
  plan.name = "survey";
  PlanWaypoint w;
  w.name = "alpha";
  w.has_position = false;
  plan.waypoints.push_back(w);
  d.plans.push_back(plan);
  auto world = World::build(d);
  ASSERT_TRUE(world.has_value()) << world.error().details.format_all();
  const PlanWaypoint& got = world->plans()[0].waypoints[0];
  EXPECT_DOUBLE_EQ(got.alt_amsl_m, 14.0);
  EXPECT_NEAR(got.enu.y(), 111.0, 1.0);
  EXPECT_NEAR(got.enu.x(), 0.0, 1e-6);
  ASSERT_NE(world->find_waypoint("alpha"), nullptr);
}

TEST(World, SegmentQueriesRespectTimeAndAltitude) {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  d.volumes.push_back(volume("late", square(f, 40, -10, 60, 10), 0, 100, TimeWindow{100, 200}));
  d.volumes.push_back(volume("high", square(f, 40, -10, 60, 10), 50, 100));
  auto w = World::build(d);
  ASSERT_TRUE(w.has_value());
  // Leg from x=0 to x=100 at 20 m, t 0 → 100: reaches the volumes at t 40..60, before "late".
  auto hits = w->volumes_crossed({Point2(0, 0), 20, 0}, {Point2(100, 0), 20, 100});
  EXPECT_TRUE(hits.empty());
  // Same leg later: inside "late" between fractions 0.4 and 0.6.
  hits = w->volumes_crossed({Point2(0, 0), 20, 150}, {Point2(100, 0), 20, 250});
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].index, 0u);
  EXPECT_NEAR(hits[0].enter_fraction, 0.4, 1e-4);
  EXPECT_NEAR(hits[0].exit_fraction, 0.5, 1e-4);  // the window closes at t = 200
  // Climbing leg: reaches 50 m at fraction 0.5, inside "high" until 0.6.
  hits = w->volumes_crossed({Point2(0, 0), 0, 0}, {Point2(100, 0), 100, 10});
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].index, 1u);
  EXPECT_NEAR(hits[0].enter_fraction, 0.5, 1e-4);
  EXPECT_NEAR(hits[0].exit_fraction, 0.6, 1e-4);
}

TEST(World, FencesAndObstacles) {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  Geofence keep_out;
  keep_out.id = "fence";
  keep_out.footprint = square(f, 40, -100, 60, 100);
  keep_out.requires_function = "precision_altitude";
  d.fences.push_back(keep_out);
  Geofence keep_in;
  keep_in.id = "field";
  keep_in.inclusion = true;
  keep_in.footprint = square(f, -200, -200, 80, 200);
  d.fences.push_back(keep_in);
  Obstacle tower;
  tower.id = "tower";
  tower.footprint.shape = Shape::circle;
  tower.footprint.center = f.to_latlon(0, 50);
  tower.footprint.radius_m = 5;
  tower.top = {30, AltitudeReference::agl};
  d.obstacles.push_back(tower);
  auto w = World::build(d);
  ASSERT_TRUE(w.has_value()) << w.error().details.format_all();
  auto fences = w->fences_crossed({Point2(0, 0), 20, 0}, {Point2(100, 0), 20, 10});
  ASSERT_EQ(fences.size(), 2u);
  EXPECT_NEAR(fences[0].enter_fraction, 0.4, 1e-4);
  EXPECT_NEAR(fences[1].enter_fraction, 0.8, 1e-4);  // leaves the field at x = 80
  EXPECT_TRUE(w->fences_crossed({Point2(0, 0), 20, 0}, {Point2(0, 100), 20, 10}).size() == 0);
  EXPECT_EQ(w->obstacles_hit({Point2(0, 0), 20, 0}, {Point2(0, 100), 20, 10}).size(), 1u);
  EXPECT_TRUE(w->obstacles_hit({Point2(0, 0), 45, 0}, {Point2(0, 100), 45, 10}).empty());
}

TEST(World, SitesNearestFirst) {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  for (int i = 0; i < 5; ++i) {
    LandingSite s;
    s.id = "H" + std::to_string(i);
    s.position = f.to_latlon(100.0 * (5 - i), 0);
    s.open = i != 2;
    d.sites.push_back(s);
  }
  auto w = World::build(d);
  ASSERT_TRUE(w.has_value());
  auto near = w->sites_near(Point2(0, 0), 350);
  ASSERT_EQ(near.size(), 2u);  // H4 (100 m), H3 (200 m); H2 closed
  EXPECT_EQ(w->sites()[near[0].index].id, "H4");
  EXPECT_EQ(w->sites()[near[1].index].id, "H3");
  EXPECT_EQ(w->sites_near(Point2(0, 0), 350, false).size(), 3u);
}

TEST(World, ClearanceOverTilesSamplesTheGround) {
  WorldData d = base();
  SrtmTile t;
  t.sw_lat_deg = 37;
  t.sw_lon_deg = -123;
  t.samples_per_side = 1201;
  auto h = std::make_shared<std::vector<std::int16_t>>(1201 * 1201, 10);
  // A 100 m ridge along one column near the origin's longitude.
  const int col = static_cast<int>(std::round((kOrigin.lon_deg + 123) * 1200));
  for (int r = 0; r < 1201; ++r) (*h)[r * 1201 + col] = 110;
  t.heights_m = h;
  d.terrain.tiles.push_back(t);
  auto w = World::build(d);
  ASSERT_TRUE(w.has_value());
  const double x_ridge = w->to_enu({kOrigin.lat_deg, -123 + col / 1200.0}).x();
  const auto c = w->clearance({Point2(x_ridge - 300, 0), 60, 0}, {Point2(x_ridge + 300, 0), 60, 1});
  EXPECT_LT(c.min_agl_m, -40.0);
  EXPECT_NEAR(c.at_fraction, 0.5, 0.05);
}

// --- random scenes against brute-force Boost.Geometry ---------------------------------------
struct Scene {
  World world;
};

Polygon2 random_polygon(double cx, double cy, double r, int n, const std::vector<int>& radii) {
  Polygon2 p;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    const double rr = r * (0.4 + 0.6 * radii[k] / 100.0);
    bg::append(p.outer(), Point2(cx + rr * std::cos(a), cy + rr * std::sin(a)));
  }
  bg::append(p.outer(), p.outer().front());
  return p;
}

World random_world() {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  const int count = *rc::gen::inRange(1, 40);
  for (int i = 0; i < count; ++i) {
    const double cx = *rc::gen::inRange(-500, 500) + 0.37;
    const double cy = *rc::gen::inRange(-500, 500) + 0.61;
    const double r = *rc::gen::inRange(10, 200) + 0.13;
    const double lo = *rc::gen::inRange(0, 100);
    const double hi = lo + *rc::gen::inRange(1, 100);
    const double t0 = *rc::gen::inRange(0, 500);
    const double t1 = t0 + *rc::gen::inRange(1, 500);
    Footprint fp;
    if (*rc::gen::inRange(0, 3) == 0) {
      fp.shape = Shape::circle;
      fp.center = f.to_latlon(cx, cy);
      fp.radius_m = r;
    } else {
      const int n = *rc::gen::inRange(3, 9);
      const auto radii = *rc::gen::container<std::vector<int>>(n, rc::gen::inRange(0, 100));
      const Polygon2 p = random_polygon(cx, cy, r, n, radii);
      for (std::size_t k = 0; k + 1 < p.outer().size(); ++k) {
        fp.ring.push_back(f.to_latlon(p.outer()[k].x(), p.outer()[k].y()));
      }
    }
    d.volumes.push_back(volume("v" + std::to_string(i), fp, lo, hi, TimeWindow{t0, t1}));
  }
  auto w = World::build(d);
  RC_ASSERT(w.has_value());
  return *w;
}

// Oracle: Boost.Geometry's own intersection of the leg with the polygon (or the circle's
// inscribed sampling), then the altitude and time limits, piece by piece.
bool oracle_crosses(const AirspaceVolume& v, const FlightPoint& a, const FlightPoint& b) {
  const double len = bg::distance(a.enu, b.enu);
  std::vector<std::pair<double, double>> pieces;
  if (v.footprint.shape == Shape::circle) {
    // Fine sampling of the leg (circles: distance test is exact per sample).
    const int n = 1000;
    bool in = false;
    double start = 0;
    for (int k = 0; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      const Point2 p(a.enu.x() + s * (b.enu.x() - a.enu.x()),
                     a.enu.y() + s * (b.enu.y() - a.enu.y()));
      const bool now = bg::distance(p, v.footprint.enu_center) <= v.footprint.radius_m;
      if (now && !in) start = s;
      if (!now && in) pieces.emplace_back(start, s);
      in = now;
    }
    if (in) pieces.emplace_back(start, 1.0);
  } else {
    bg::model::linestring<Point2> leg{a.enu, b.enu};
    bg::model::multi_linestring<bg::model::linestring<Point2>> out;
    bg::intersection(leg, v.footprint.enu_polygon, out);
    for (const auto& ls : out) {
      if (ls.size() < 2) continue;
      double s0 = bg::distance(a.enu, ls.front()) / len;
      double s1 = bg::distance(a.enu, ls.back()) / len;
      if (s0 > s1) std::swap(s0, s1);
      pieces.emplace_back(s0, s1);
    }
  }
  for (auto [s0, s1] : pieces) {
    // Within the piece, the altitude and time constraints are linear in s.
    double lo = s0, hi = s1;
    auto clip = [&](double v0, double v1, double min, double max) {
      for (int k = 0; k <= 1; ++k) (void)k;
      const double dv = v1 - v0;
      if (dv == 0) {
        if (v0 < min || v0 > max) hi = lo - 1;
        return;
      }
      double a0 = (min - v0) / dv, a1 = (max - v0) / dv;
      if (a0 > a1) std::swap(a0, a1);
      lo = std::max(lo, a0);
      hi = std::min(hi, a1);
    };
    clip(a.alt_amsl_m, b.alt_amsl_m, v.band.lower_amsl_m, v.band.upper_amsl_m);
    clip(a.t_s, b.t_s, v.window.start_s, v.window.end_s);
    if (hi - lo > 1e-6) return true;
  }
  return false;
}

RC_GTEST_PROP(WorldQueries, IndexedEqualsLinearAndOracle, ()) {
  const World w = random_world();
  for (int q = 0; q < 10; ++q) {
    const FlightPoint a{
        Point2(*rc::gen::inRange(-700, 700) + 0.5, *rc::gen::inRange(-700, 700) + 0.25),
        static_cast<double>(*rc::gen::inRange(0, 200)),
        static_cast<double>(*rc::gen::inRange(0, 800))};
    const FlightPoint b{
        Point2(*rc::gen::inRange(-700, 700) + 0.75, *rc::gen::inRange(-700, 700) + 0.125),
        static_cast<double>(*rc::gen::inRange(0, 200)), a.t_s + *rc::gen::inRange(1, 300)};
    const auto indexed = w.volumes_crossed(a, b);
    const auto linear = w.volumes_crossed(a, b, Lookup::linear);
    RC_ASSERT(indexed.size() == linear.size());
    for (std::size_t i = 0; i < indexed.size(); ++i) {
      RC_ASSERT(indexed[i].index == linear[i].index);
    }
    std::vector<std::size_t> got;
    for (const auto& c : indexed) got.push_back(c.index);
    for (std::size_t i = 0; i < w.volumes().size(); ++i) {
      const bool expected = oracle_crosses(w.volumes()[i], a, b);
      const bool actual = std::find(got.begin(), got.end(), i) != got.end();
      // Near-tangent pieces shorter than the oracle's resolution may differ; skip those.
      if (expected != actual) {
        const auto& c = std::find_if(indexed.begin(), indexed.end(),
                                     [&](const Crossing& x) { return x.index == i; });
        if (actual)
          RC_ASSERT(c->exit_fraction - c->enter_fraction < 3e-3);
        else
          RC_FAIL("oracle found a crossing the world missed");
      }
    }
    // Points: indexed == linear == direct Boost.Geometry test.
    const auto pi = w.volumes_at(a);
    RC_ASSERT(pi == w.volumes_at(a, Lookup::linear));
    std::vector<std::size_t> brute;
    for (std::size_t i = 0; i < w.volumes().size(); ++i) {
      const auto& v = w.volumes()[i];
      const bool in_shape =
          v.footprint.shape == Shape::circle
              ? bg::distance(a.enu, v.footprint.enu_center) <= v.footprint.radius_m
              : bg::covered_by(a.enu, v.footprint.enu_polygon);
      if (in_shape && v.window.contains(a.t_s) && a.alt_amsl_m >= v.band.lower_amsl_m &&
          a.alt_amsl_m <= v.band.upper_amsl_m)
        brute.push_back(i);
    }
    RC_ASSERT(pi == brute);
  }
}

// A sampling checker asks volumes_meeting once for a leg's box, then volume_contains at each
// sample: the answer at every sample must be volumes_at's.
RC_GTEST_PROP(WorldQueries, VolumesMeetingARegionThenContainsEqualsVolumesAt, ()) {
  const World w = random_world();
  for (int q = 0; q < 5; ++q) {
    const Point2 a(*rc::gen::inRange(-700, 700) + 0.5, *rc::gen::inRange(-700, 700) + 0.25);
    const Point2 b(*rc::gen::inRange(-700, 700) + 0.75, *rc::gen::inRange(-700, 700) + 0.125);
    const double alt0 = *rc::gen::inRange(0, 200), alt1 = *rc::gen::inRange(0, 200);
    const double t0 = *rc::gen::inRange(0, 800), t1 = t0 + *rc::gen::inRange(1, 300);
    const int n = 200;
    std::vector<FlightPoint> samples;
    Box2 region(a, a);
    for (int k = 0; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      samples.push_back({Point2(a.x() + s * (b.x() - a.x()), a.y() + s * (b.y() - a.y())),
                         alt0 + s * (alt1 - alt0), t0 + s * (t1 - t0)});
      bg::expand(region, samples.back().enu);
    }
    const auto near = w.volumes_meeting(region);
    RC_ASSERT(std::is_sorted(near.begin(), near.end()));
    for (const auto& p : samples) {
      std::vector<std::size_t> got;
      for (std::size_t i : near)
        if (w.volume_contains(i, p)) got.push_back(i);
      RC_ASSERT(got == w.volumes_at(p));
    }
  }
}

RC_GTEST_PROP(WorldQueries, SitesNearIndexedEqualsLinear, ()) {
  const core::LocalFrame f(kOrigin);
  WorldData d = base();
  const int n = *rc::gen::inRange(0, 60);
  for (int i = 0; i < n; ++i) {
    LandingSite s;
    s.id = "s" + std::to_string(i);
    s.position = f.to_latlon(*rc::gen::inRange(-2000, 2000), *rc::gen::inRange(-2000, 2000));
    s.open = *rc::gen::inRange(0, 4) != 0;
    d.sites.push_back(s);
  }
  auto w = World::build(d);
  RC_ASSERT(w.has_value());
  const Point2 p(*rc::gen::inRange(-2000, 2000), *rc::gen::inRange(-2000, 2000));
  const double r = *rc::gen::inRange(0, 3000);
  const auto a = w->sites_near(p, r);
  const auto b = w->sites_near(p, r, true, Lookup::linear);
  RC_ASSERT(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) RC_ASSERT(a[i].index == b[i].index);
  for (std::size_t i = 1; i < a.size(); ++i) RC_ASSERT(a[i - 1].distance_m <= a[i].distance_m);
}

}  // namespace
}  // namespace haven::world
