#include "haven/io/world_formats.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>
#include <unistd.h>

#include "haven/core/file.hpp"
#include "haven/core/located_json.hpp"
#include "haven/io/time.hpp"
#include "haven/world/db.hpp"
#include "haven/world/load.hpp"

namespace haven::io {
namespace {

using core::AltitudeReference;
using world::World;
using world::WorldData;

// The minimal plan of formats.md §1, verbatim.
constexpr const char* kMinimalPlan = R"({
  "fileType": "Plan", "version": 1, "groundStation": "haven",
  "mission": {
    "version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 12, "hoverSpeed": 6,
    "globalPlanAltitudeMode": 1, "plannedHomePosition": [46.5200, 6.5600, 380.0],
    "items": [
      {"type": "SimpleItem", "command": 22, "frame": 3, "autoContinue": true, "doJumpId": 1,
       "params": [0, 0, 0, null, 46.5200, 6.5600, 40], "AltitudeMode": 1, "Altitude": 40, "AMSLAltAboveTerrain": null},
      {"type": "SimpleItem", "command": 178, "frame": 2, "autoContinue": true, "doJumpId": 2,
       "params": [1, 8, -1, 0, 0, 0, 0]},
      {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true, "doJumpId": 3,
       "params": [0, 0, 0, null, 46.5230, 6.5650, 60], "AltitudeMode": 1, "Altitude": 60, "AMSLAltAboveTerrain": null},
      {"type": "SimpleItem", "command": 19, "frame": 3, "autoContinue": true, "doJumpId": 4,
       "params": [20, 0, 25, 0, 46.5250, 6.5610, 60], "AltitudeMode": 1, "Altitude": 60, "AMSLAltAboveTerrain": null},
      {"type": "SimpleItem", "command": 21, "frame": 3, "autoContinue": true, "doJumpId": 5,
       "params": [0, 0, 0, null, 46.5205, 6.5602, 0], "AltitudeMode": 1, "Altitude": 0, "AMSLAltAboveTerrain": null}
    ]
  },
  "geoFence": {"version": 2,
    "polygons": [{"version": 1, "inclusion": true,
                  "polygon": [[46.5180, 6.5550], [46.5280, 6.5550], [46.5280, 6.5700], [46.5180, 6.5700]]}],
    "circles":  [{"version": 1, "inclusion": false, "circle": {"center": [46.5240, 6.5680], "radius": 50}}]},
  "rallyPoints": {"version": 2, "points": [[46.5190, 6.5580, 30]]}
})";

constexpr const char* kWpl =
    "QGC WPL 110\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t46.5200000\t6.5600000\t380.000000\t1\n"
    "1\t0\t3\t22\t0\t0\t0\t0\t46.5200000\t6.5600000\t40.000000\t1\n"
    "2\t0\t3\t16\t0\t0\t0\t0\t46.5230000\t6.5650000\t60.000000\t1\n"
    "3\t0\t3\t21\t0\t0\t0\t0\t46.5205000\t6.5602000\t0.000000\t1\n";

// The ASTM example of formats.md §4.
constexpr const char* kIntent = R"({"operational_intent": {
  "reference": {"id": "3f0c2a9e-6b1d-4c8e-9a57-2d4b8e1f0c11", "manager": "uss-a", "uss_availability": "Normal",
    "version": 1, "state": "Activated", "uss_base_url": "https://uss-a.example",
    "subscription_id": "8d1e4b2a-0c3f-4e6d-b1a9-7f2c5e8d9a00",
    "time_start": {"value": "2025-06-01T10:00:00Z", "format": "RFC3339"},
    "time_end":   {"value": "2025-06-01T10:30:00Z", "format": "RFC3339"}},
  "details": {"priority": 0, "off_nominal_volumes": [], "volumes": [
    {"volume": {"outline_polygon": {"vertices": [{"lat": 46.5210, "lng": 6.5620}, {"lat": 46.5210, "lng": 6.5660},
                                                 {"lat": 46.5240, "lng": 6.5660}, {"lat": 46.5240, "lng": 6.5620}]},
                "altitude_lower": {"value": 400.0, "reference": "W84", "units": "M"},
                "altitude_upper": {"value": 480.0, "reference": "W84", "units": "M"}},
     "time_start": {"value": "2025-06-01T10:00:00Z", "format": "RFC3339"},
     "time_end":   {"value": "2025-06-01T10:12:00Z", "format": "RFC3339"}},
    {"volume": {"outline_circle": {"center": {"lat": 46.5245, "lng": 6.5665}, "radius": {"value": 60, "units": "M"}},
                "altitude_lower": {"value": 400.0, "reference": "W84", "units": "M"},
                "altitude_upper": {"value": 470.0, "reference": "W84", "units": "M"}},
     "time_start": {"value": "2025-06-01T10:12:00Z", "format": "RFC3339"},
     "time_end":   {"value": "2025-06-01T10:30:00Z", "format": "RFC3339"}}]}}})";

World build(WorldData d) {
  auto w = World::build(std::move(d));
  EXPECT_TRUE(w.has_value()) << (w ? "" : w.error().details.format_all());
  return w ? std::move(*w) : World();
}

void same_height(double a, double b) {
  if (std::isinf(a) || std::isinf(b))
    EXPECT_EQ(a, b);
  else
    EXPECT_NEAR(a, b, 1e-6);
}

// The same world: every entity, position (to 1e-7°), height and property equal.
void expect_same(const World& a, const World& b, double deg = 1e-9) {
  const auto& x = a.data();
  const auto& y = b.data();
  auto near = [&](core::LatLon p, core::LatLon q) {
    EXPECT_NEAR(p.lat_deg, q.lat_deg, deg);
    EXPECT_NEAR(p.lon_deg, q.lon_deg, deg);
  };
  ASSERT_EQ(x.plans.size(), y.plans.size());
  for (std::size_t i = 0; i < x.plans.size(); ++i) {
    const auto& p = x.plans[i];
    const auto& q = y.plans[i];
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.allow_shortcuts, q.allow_shortcuts);
    EXPECT_EQ(p.survey_functions, q.survey_functions);
    ASSERT_EQ(p.waypoints.size(), q.waypoints.size());
    for (std::size_t k = 0; k < p.waypoints.size(); ++k) {
      const auto& u = p.waypoints[k];
      const auto& v = q.waypoints[k];
      near(u.position, v.position);
      EXPECT_NEAR(u.alt_amsl_m, v.alt_amsl_m, 1e-6);
      EXPECT_EQ(u.tags, v.tags);
      EXPECT_EQ(u.name, v.name);
      EXPECT_EQ(u.command, v.command);
      EXPECT_DOUBLE_EQ(u.speed_mps, v.speed_mps);
      EXPECT_DOUBLE_EQ(u.hold_s, v.hold_s);
    }
  }
  ASSERT_EQ(x.waypoints.size(), y.waypoints.size());
  for (std::size_t i = 0; i < x.waypoints.size(); ++i) {
    EXPECT_EQ(x.waypoints[i].name, y.waypoints[i].name);
    near(x.waypoints[i].position, y.waypoints[i].position);
    EXPECT_NEAR(x.waypoints[i].alt_amsl_m, y.waypoints[i].alt_amsl_m, 1e-6);
  }
  ASSERT_EQ(x.sites.size(), y.sites.size());
  for (std::size_t i = 0; i < x.sites.size(); ++i) {
    near(x.sites[i].position, y.sites[i].position);
    EXPECT_EQ(x.sites[i].routes.size(), y.sites[i].routes.size());
  }
  ASSERT_EQ(x.volumes.size(), y.volumes.size());
  for (std::size_t i = 0; i < x.volumes.size(); ++i) {
    const auto& u = x.volumes[i];
    const auto& v = y.volumes[i];
    EXPECT_EQ(u.id, v.id);
    EXPECT_EQ(u.kind, v.kind);
    EXPECT_EQ(u.footprint.shape, v.footprint.shape);
    ASSERT_EQ(u.footprint.ring.size(), v.footprint.ring.size());
    for (std::size_t k = 0; k < u.footprint.ring.size(); ++k)
      near(u.footprint.ring[k], v.footprint.ring[k]);
    same_height(u.band.lower_amsl_m, v.band.lower_amsl_m);
    same_height(u.band.upper_amsl_m, v.band.upper_amsl_m);
    EXPECT_EQ(u.window, v.window);
  }
  ASSERT_EQ(x.fences.size(), y.fences.size());
  for (std::size_t i = 0; i < x.fences.size(); ++i) {
    EXPECT_EQ(x.fences[i].inclusion, y.fences[i].inclusion);
    EXPECT_EQ(x.fences[i].requires_function, y.fences[i].requires_function);
    EXPECT_EQ(x.fences[i].footprint.shape, y.fences[i].footprint.shape);
    EXPECT_NEAR(x.fences[i].footprint.radius_m, y.fences[i].footprint.radius_m, 1e-9);
  }
  ASSERT_EQ(x.obstacles.size(), y.obstacles.size());
}

TEST(QgcPlan, ReadsTheMinimalPlanOfFormatsMd) {
  auto d = read_qgc_plan(kMinimalPlan, "min.plan");
  ASSERT_TRUE(d.has_value()) << d.error().details.format_all();
  ASSERT_EQ(d->plans.size(), 1u);
  const auto& p = d->plans[0];
  EXPECT_EQ(p.name, "min");
  ASSERT_EQ(p.waypoints.size(),
            4u);  // takeoff, waypoint, loiter, land (DO_CHANGE_SPEED is not one)
  EXPECT_EQ(p.waypoints[0].command, world::WaypointCommand::takeoff);
  EXPECT_EQ(p.waypoints[2].command, world::WaypointCommand::loiter_time);
  EXPECT_DOUBLE_EQ(p.waypoints[2].hold_s, 20);
  EXPECT_DOUBLE_EQ(p.waypoints[1].speed_mps, 8);  // after DO_CHANGE_SPEED 8 m/s
  EXPECT_DOUBLE_EQ(p.waypoints[0].speed_mps, 0);
  EXPECT_EQ(p.waypoints[1].altitude, (core::Altitude{60, AltitudeReference::above_home}));
  ASSERT_TRUE(p.home_amsl_m.has_value());
  EXPECT_DOUBLE_EQ(*p.home_amsl_m, 380);
  ASSERT_EQ(d->fences.size(), 2u);
  EXPECT_TRUE(d->fences[0].inclusion);
  EXPECT_EQ(d->fences[1].footprint.shape, world::Shape::circle);
  ASSERT_EQ(d->sites.size(), 1u);
  const World w = build(*d);
  EXPECT_DOUBLE_EQ(w.plans()[0].waypoints[1].alt_amsl_m, 440);
}

TEST(QgcPlan, MissingRequiredKeysAreAllReportedWithPlaces) {
  const std::string text =
      "{\n  \"fileType\": \"Plan\",\n  \"version\": 1,\n"
      "  \"mission\": {\"version\": 2, \"items\": [\n"
      "    {\"type\": \"SimpleItem\", \"command\": 16, \"frame\": 3,\n"
      "     \"params\": [0, 0, 0]}]}\n}\n";
  auto d = read_qgc_plan(text, "bad.plan");
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().kind, core::ErrorKind::parse);
  const std::string all = d.error().details.format_all();
  EXPECT_NE(all.find("bad.plan:1:1: error: missing required key \"groundStation\""),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("missing required key \"geoFence\""), std::string::npos) << all;
  EXPECT_NE(all.find("missing required key \"rallyPoints\""), std::string::npos) << all;
  EXPECT_NE(all.find("bad.plan:4:14: error: missing required key \"firmwareType\""),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.plan:5:5: error: missing required key \"autoContinue\""),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.plan:6:16: error: params must have exactly 7 entries, has 3"),
            std::string::npos)
      << all;
}

TEST(QgcPlan, WriterEmitsEveryKeyQgcRequires) {
  auto d = read_qgc_plan(kMinimalPlan, "min.plan");
  ASSERT_TRUE(d.has_value());
  const World w = build(*d);
  auto text = write_qgc_plan(w, w.plans()[0]);
  ASSERT_TRUE(text.has_value());
  auto root = core::parse_located_json(*text, "out.plan");
  ASSERT_TRUE(root.has_value());
  for (const char* key :
       {"fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"}) {
    EXPECT_NE(root->find(key), nullptr) << key;
  }
  const auto* mission = root->find("mission");
  for (const char* key : {"version", "firmwareType", "items", "plannedHomePosition"}) {
    EXPECT_NE(mission->find(key), nullptr) << key;
  }
  for (const auto& item : mission->find("items")->items) {
    for (const char* key : {"type", "frame", "command", "params", "autoContinue"}) {
      EXPECT_NE(item.find(key), nullptr) << key;
    }
    EXPECT_EQ(item.find("params")->items.size(), 7u);
    const bool a = item.find("AltitudeMode"), b = item.find("Altitude"),
               c = item.find("AMSLAltAboveTerrain");
    EXPECT_TRUE(a == b && b == c);
  }
  const auto* fence = root->find("geoFence");
  EXPECT_EQ(fence->find("version")->number, 2);
  EXPECT_NE(fence->find("circles"), nullptr);
  EXPECT_NE(fence->find("polygons"), nullptr);
  EXPECT_EQ(root->find("rallyPoints")->find("version")->number, 2);
}

TEST(QgcPlan, ReadWriteReadGivesTheSameWorld) {
  auto d = read_qgc_plan(kMinimalPlan, "min.plan");
  ASSERT_TRUE(d.has_value());
  const World w1 = build(*d);
  auto text = write_qgc_plan(w1, w1.plans()[0]);
  ASSERT_TRUE(text.has_value());
  auto d2 = read_qgc_plan(*text, "min.plan");
  ASSERT_TRUE(d2.has_value()) << d2.error().details.format_all();
  const World w2 = build(*d2);
  expect_same(w1, w2);
  // And the writer is deterministic.
  EXPECT_EQ(*text, *write_qgc_plan(w2, w2.plans()[0]));
}

TEST(Wpl, ReadsTheFormatsMdExample) {
  auto d = read_wpl(kWpl, "m.waypoints");
  ASSERT_TRUE(d.has_value()) << d.error().details.format_all();
  ASSERT_EQ(d->plans[0].waypoints.size(), 3u);
  EXPECT_DOUBLE_EQ(*d->plans[0].home_amsl_m, 380);
  EXPECT_DOUBLE_EQ(d->plans[0].waypoints[1].position.lat_deg, 46.523);
  const World w = build(*d);
  EXPECT_DOUBLE_EQ(w.plans()[0].waypoints[1].alt_amsl_m, 440);
}

TEST(Wpl, ReadWriteReadGivesTheSameWorldAndPlanMatches) {
  auto from_plan = read_qgc_plan(kMinimalPlan, "min.plan");
  ASSERT_TRUE(from_plan.has_value());
  from_plan->fences.clear();
  from_plan->sites.clear();
  const World w1 = build(*from_plan);
  auto text = write_wpl(w1, w1.plans()[0]);
  ASSERT_TRUE(text.has_value());
  auto d2 = read_wpl(*text, "min.waypoints");
  ASSERT_TRUE(d2.has_value()) << d2.error().details.format_all();
  // WPL carries no names or tags: compare positions, heights, commands, speeds.
  const World w2 = build(*d2);
  ASSERT_EQ(w2.plans()[0].waypoints.size(), w1.plans()[0].waypoints.size());
  for (std::size_t i = 0; i < w1.plans()[0].waypoints.size(); ++i) {
    const auto& a = w1.plans()[0].waypoints[i];
    const auto& b = w2.plans()[0].waypoints[i];
    EXPECT_NEAR(a.position.lat_deg, b.position.lat_deg, 1e-8);
    EXPECT_NEAR(a.position.lon_deg, b.position.lon_deg, 1e-8);
    EXPECT_NEAR(a.alt_amsl_m, b.alt_amsl_m, 1e-6);
    EXPECT_EQ(a.command, b.command);
    EXPECT_DOUBLE_EQ(a.speed_mps, b.speed_mps);
  }
  auto d3 = read_wpl(*write_wpl(w2, w2.plans()[0]), "again.waypoints");
  ASSERT_TRUE(d3.has_value());
  EXPECT_EQ(*write_wpl(w2, w2.plans()[0]), *write_wpl(build(*d3), build(*d3).plans()[0]));
}

TEST(Wpl, LocatedErrors) {
  auto d = read_wpl(
      "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t46.52\t6.56\t380\t1\n1\t0\t3\t16\n"
      "2\t0\t3\t16\t0\t0\t0\t0\tabc\t6.56\t380\t1\n",
      "bad.txt");
  ASSERT_FALSE(d.has_value());
  const std::string all = d.error().details.format_all();
  EXPECT_NE(all.find("bad.txt:3:1: error: expected 12 TAB-separated fields, got 4"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.txt:4:18: error: field 9 \"abc\" is not a number"), std::string::npos)
      << all;
  EXPECT_FALSE(read_wpl("QGC WPL 120\n", "old.txt").has_value());
}

TEST(F3548, ReadsTheFormatsMdIntent) {
  auto d = read_f3548(kIntent, "oi.json");
  ASSERT_TRUE(d.has_value()) << d.error().details.format_all();
  ASSERT_EQ(d->volumes.size(), 2u);
  const auto& v = d->volumes[0];
  EXPECT_EQ(v.kind, world::VolumeKind::reserved_other);
  EXPECT_EQ(v.owner, "uss-a");
  EXPECT_EQ(v.id, "3f0c2a9e-6b1d-4c8e-9a57-2d4b8e1f0c11#1");
  EXPECT_EQ(v.band.lower, (core::Altitude{400, AltitudeReference::ellipsoid}));
  EXPECT_DOUBLE_EQ(v.window.start_s, *parse_rfc3339("2025-06-01T10:00:00Z"));
  EXPECT_DOUBLE_EQ(v.window.end_s - v.window.start_s, 720);
  EXPECT_EQ(d->volumes[1].footprint.shape, world::Shape::circle);
  EXPECT_DOUBLE_EQ(d->volumes[1].footprint.radius_m, 60);
  // W84 → AMSL through the world's geoid offset (N = +50 m around Lausanne, roughly).
  d->datum.geoid_offset_m = 50;
  const World w = build(*d);
  EXPECT_DOUBLE_EQ(w.volumes()[0].band.lower_amsl_m, 350);
  // Bare Volume4D lists too.
  auto bare = read_f3548(R"([{"volume": {"outline_circle": {"center": {"lat": 1, "lng": 2},
      "radius": {"value": 5, "units": "M"}}, "altitude_lower": {"value": 0, "reference": "W84", "units": "M"},
      "altitude_upper": {"value": 9, "reference": "W84", "units": "M"}}}])",
                         "bare.json");
  ASSERT_TRUE(bare.has_value()) << bare.error().details.format_all();
  EXPECT_EQ(bare->volumes.size(), 1u);
}

TEST(F3548, RejectsNonW84AndRepeatedVertexWithPlaces) {
  auto d = read_f3548(
      R"({"volume": {"outline_polygon": {"vertices": [{"lat": 1, "lng": 2}, {"lat": 1, "lng": 3},
  {"lat": 2, "lng": 3}, {"lat": 1, "lng": 2}]},
  "altitude_lower": {"value": 0, "reference": "AGL", "units": "M"},
  "altitude_upper": {"value": 9, "reference": "W84", "units": "FT"}}})",
      "v.json");
  ASSERT_FALSE(d.has_value());
  const std::string all = d.error().details.format_all();
  EXPECT_NE(all.find("v.json:1:45: error: the last vertex must not repeat the first"),
            std::string::npos)
      << all;
}

TEST(F3548, LowerAboveUpperAndBackwardsTimeAreInvalid) {
  auto d = read_f3548(R"({"volume": {"outline_circle": {"center": {"lat": 1, "lng": 2},
      "radius": {"value": 5, "units": "M"}}, "altitude_lower": {"value": 90, "reference": "W84", "units": "M"},
      "altitude_upper": {"value": 9, "reference": "W84", "units": "M"}},
      "time_start": {"value": "2025-06-01T10:00:00Z", "format": "RFC3339"},
      "time_end": {"value": "2025-06-01T09:00:00Z", "format": "RFC3339"}})",
                      "v.json");
  ASSERT_TRUE(d.has_value());
  auto w = World::build(*d);
  ASSERT_FALSE(w.has_value());
  const std::string all = w.error().details.format_all();
  EXPECT_NE(all.find("v.json:1:1: error: volume 'v#1': time window ends"), std::string::npos)
      << all;
  EXPECT_NE(all.find("lower limit 90 m W84 is above upper limit 9 m W84"), std::string::npos)
      << all;
}

constexpr const char* kGeoJson = R"({"type": "FeatureCollection", "features": [
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[-122.06, 37.41], [-122.05, 37.41], [-122.05, 37.42], [-122.06, 37.42], [-122.06, 37.41]]]},
   "properties": {"kind": "reserved_other", "id": "ccw", "lowerLimit": 0, "upperLimit": 400, "uomDimensions": "FT",
                  "lowerVerticalReference": "AGL", "upperVerticalReference": "AGL", "timeStart": "2025-06-01T10:00:00Z"}},
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[-122.06, 37.41], [-122.06, 37.42], [-122.05, 37.42], [-122.05, 37.41], [-122.06, 37.41]]]},
   "properties": {"kind": "no_fly", "id": "cw"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-122.055, 37.415]},
   "properties": {"kind": "geofence_exclude", "id": "disc", "radius": 30, "requiresFunction": "precision_altitude"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-122.057, 37.413]},
   "properties": {"kind": "landing_site", "id": "H1", "name": "pad"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-122.056, 37.414, 20]},
   "properties": {"kind": "waypoint", "name": "A"}},
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[-122.059, 37.411], [-122.058, 37.411], [-122.058, 37.412], [-122.059, 37.411]]]},
   "properties": {"kind": "obstacle", "id": "mast", "upperLimit": 25}},
  {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[-122.056, 37.414, 4], [-122.0565, 37.4145, 4]]},
   "properties": {"kind": "flight_plan", "name": "m", "altitudeReference": "AGL", "allowShortcuts": false,
                  "waypoints": [{"name": "A", "byName": true, "tags": ["survey", "ad_allowed"]}, {"tags": ["no_skip"], "speed": 3}]}}
]})";

TEST(GeoJson, ReadsEveryKindAndBothWindings) {
  auto d = read_geojson(kGeoJson, "w.geojson");
  ASSERT_TRUE(d.has_value()) << d.error().details.format_all();
  EXPECT_EQ(d->volumes.size(), 2u);
  EXPECT_EQ(d->fences.size(), 1u);
  EXPECT_EQ(d->sites.size(), 1u);
  EXPECT_EQ(d->waypoints.size(), 1u);
  EXPECT_EQ(d->obstacles.size(), 1u);
  ASSERT_EQ(d->plans.size(), 1u);
  EXPECT_DOUBLE_EQ(d->volumes[0].band.upper.value_m, 400 * 0.3048);
  const World w = build(*d);
  // Both windings: the same square, both contain its centre.
  const auto centre = w.to_enu({37.415, -122.055});
  EXPECT_EQ(w.volumes_at({centre, 50, 1.8e9}).size(), 2u);
  EXPECT_EQ(w.plans()[0].waypoints[0].position, (core::LatLon{37.414, -122.056}));  // by name
  EXPECT_TRUE(w.plans()[0].waypoints[0].has(world::tags::kAdAllowed));
  EXPECT_FALSE(w.plans()[0].allow_shortcuts);
}

TEST(Sources, ADatabaseIsToldByItsHeaderNotOnlyByItsName) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("haven-sources-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto db_path = dir / "onboard";  // no extension: only the header tells
  const auto geojson_path = dir / "w.geojson";
  {
    auto d = read_geojson(kGeoJson, "w.geojson");
    ASSERT_TRUE(d.has_value());
    auto db = world::Database::open(db_path);
    ASSERT_TRUE(db.has_value());
    ASSERT_TRUE(db->import(*d).has_value());
    std::FILE* f = std::fopen(geojson_path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs(kGeoJson, f);
    std::fclose(f);
  }
  EXPECT_TRUE(is_database_file(db_path));
  EXPECT_FALSE(is_database_file(geojson_path));
  EXPECT_TRUE(is_database_file(dir / "missing.sqlite"));  // by name
  EXPECT_FALSE(is_database_file(dir / "missing"));
  const auto from_db = read_world_source(db_path);
  const auto from_file = read_world_source(geojson_path);
  ASSERT_TRUE(from_db.has_value()) << from_db.error().message;
  ASSERT_TRUE(from_file.has_value()) << from_file.error().details.format_all();
  EXPECT_EQ(from_db->volumes.size(), from_file->volumes.size());
  EXPECT_EQ(from_db->sites.size(), from_file->sites.size());
  // A format named on the command line wins over the header.
  EXPECT_FALSE(read_world_source(db_path, SourceKind::geojson).has_value());
  std::filesystem::remove_all(dir);
}

TEST(GeoJson, ReadWriteReadGivesTheSameWorld) {
  auto d = read_geojson(kGeoJson, "w.geojson");
  ASSERT_TRUE(d.has_value());
  d->datum.home_amsl_m = 12;
  d->datum.geoid_offset_m = -32;
  const World w1 = build(*d);
  const std::string text = write_geojson(w1);
  auto d2 = read_geojson(text, "out.geojson");
  ASSERT_TRUE(d2.has_value()) << d2.error().details.format_all();
  const World w2 = build(*d2);
  expect_same(w1, w2);
  EXPECT_EQ(text, write_geojson(w2));
}

TEST(GeoJson, LocatedErrors) {
  auto d = read_geojson(R"({"type": "FeatureCollection", "features": [
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 1]]]}, "properties": {"kind": "no_fly"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}, "properties": {"kind": "helipad"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}, "properties": {"kind": "landing_site", "open": "yes"}}
]})",
                        "e.geojson");
  ASSERT_FALSE(d.has_value());
  const std::string all = d.error().details.format_all();
  EXPECT_NE(all.find("e.geojson:2:71: error: a linear ring must end where it starts"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("e.geojson:3:100: error: unknown kind \"helipad\""), std::string::npos) << all;
  EXPECT_NE(all.find("e.geojson:4:124: error: \"open\" must be true or false"), std::string::npos)
      << all;
}

TEST(GeoJson, SelfIntersectingPolygonIsLocated) {
  auto d = read_geojson(R"({"type": "FeatureCollection", "features": [
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]]},
   "properties": {"kind": "no_fly", "id": "bow"}}]})",
                        "bow.geojson");
  ASSERT_TRUE(d.has_value());
  auto w = World::build(*d);
  ASSERT_FALSE(w.has_value());
  EXPECT_NE(w.error().details.format_all().find(
                "bow.geojson:2:3: error: volume 'bow': the polygon is not valid"),
            std::string::npos)
      << w.error().details.format_all();
}

TEST(Time, Rfc3339) {
  EXPECT_EQ(parse_rfc3339("1970-01-01T00:00:00Z"), 0.0);
  EXPECT_EQ(parse_rfc3339("2025-06-01T10:00:00Z"), 1748772000.0);
  EXPECT_EQ(parse_rfc3339("2025-06-01T12:00:00+02:00"), 1748772000.0);
  EXPECT_EQ(parse_rfc3339("2024-02-29T00:00:00.5Z"), 1709164800.5);
  EXPECT_FALSE(parse_rfc3339("2025-02-29T00:00:00Z").has_value());
  EXPECT_FALSE(parse_rfc3339("2025-06-01T10:00:00").has_value());
  EXPECT_EQ(format_rfc3339(1748772000.0), "2025-06-01T10:00:00Z");
  EXPECT_EQ(format_rfc3339(1709164800.5), "2024-02-29T00:00:00.500Z");
}

RC_GTEST_PROP(Time, FormatParseRoundTrip, ()) {
  const double t =
      *rc::gen::inRange(-2'000'000'000, 2'000'000'000) + *rc::gen::inRange(0, 999) / 1000.0;
  const auto back = parse_rfc3339(format_rfc3339(t));
  RC_ASSERT(back.has_value());
  RC_ASSERT(std::abs(*back - t) < 1e-6);
}

TEST(Detect, KindsByContent) {
  EXPECT_EQ(*detect_kind("a.json", kMinimalPlan), SourceKind::qgc_plan);
  EXPECT_EQ(*detect_kind("a.txt", kWpl), SourceKind::wpl);
  EXPECT_EQ(*detect_kind("a.json", kGeoJson), SourceKind::geojson);
  EXPECT_EQ(*detect_kind("a.json", kIntent), SourceKind::f3548);
  EXPECT_FALSE(detect_kind("a.json", "{\"hello\": 1}").has_value());
}

TEST(Srtm, ParsesTilesBySizeAndName) {
  std::vector<std::byte> bytes(1201 * 1201 * 2, std::byte{0});
  bytes[0] = std::byte{0x01};  // north-west sample = 256 + 2 = 258 m
  bytes[1] = std::byte{0x02};
  auto d = read_srtm(bytes, "dir/N37W123.hgt");
  ASSERT_TRUE(d.has_value()) << d.error().message;
  const auto& t = d->terrain.tiles[0];
  EXPECT_EQ(t.sw_lat_deg, 37);
  EXPECT_EQ(t.sw_lon_deg, -123);
  EXPECT_EQ((*t.heights_m)[0], 258);
  world::Terrain terrain(d->terrain);
  EXPECT_DOUBLE_EQ(terrain.elevation_amsl_m({38.0, -123.0}), 258);
  EXPECT_DOUBLE_EQ(terrain.elevation_amsl_m({37.5, -122.5}), 0);
  EXPECT_EQ(world::encode_srtm_hgt(t), bytes);
  EXPECT_FALSE(read_srtm(std::span(bytes).first(100), "N37W123.hgt").has_value());
  EXPECT_FALSE(read_srtm(bytes, "tile.hgt").has_value());
}

// The S1000 case-study world of examples/s1000 (README there): the facts the planner relies on.
TEST(S1000, TheCaseStudyWorldHasTheGeometryOfSection6) {
  const std::string dir = std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/";
  auto w = world::load_world({dir + "world/field.geojson", dir + "world/fence.geojson",
                              dir + "world/others.f3548.json", dir + "mission.plan"});
  ASSERT_TRUE(w.has_value()) << w.error().message << "\n" << w.error().details.format_all();
  const auto* plan = w->find_plan("survey");
  ASSERT_NE(plan, nullptr);
  EXPECT_FALSE(plan->allow_shortcuts);
  EXPECT_GE(plan->waypoints.size(), 8u);
  int ad = 0;
  for (const auto& p : plan->waypoints) {
    ad += p.has(world::tags::kAdAllowed);
    EXPECT_NEAR(p.alt_amsl_m - w->terrain_amsl_m(p.position), 4.0, 1e-9);
    // Every survey waypoint lies in the own operating volume.
    const auto in = w->volumes_at({p.enu, p.alt_amsl_m, 0});
    ASSERT_EQ(in.size(), 1u);
    EXPECT_EQ(w->volumes()[in[0]].kind, world::VolumeKind::own_operating);
  }
  EXPECT_GE(ad, 2);
  ASSERT_EQ(w->sites().size(), 3u);
  const double cruise = 10.0 + 15.0;
  auto leg = [&](world::Point2 a, world::Point2 b) {
    return std::pair{world::FlightPoint{a, cruise, 0}, world::FlightPoint{b, cruise, 100}};
  };
  // SOUTH: the stored route crosses the fence that needs precision altitude.
  const auto* south = w->find_site("SOUTH");
  ASSERT_NE(south, nullptr);
  {
    auto [a, b] = leg(south->routes[0].points.front().enu, south->enu);
    const auto f = w->fences_crossed(a, b);
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(w->fences()[f[0].index].requires_function, "precision_altitude");
  }
  // NORTHWEST: every straight approach from outside the enclosure crosses others' volumes.
  const auto* nw = w->find_site("NORTHWEST");
  ASSERT_NE(nw, nullptr);
  for (int k = 0; k < 72; ++k) {
    const double a = k * 5.0 * M_PI / 180.0;
    const world::Point2 far(nw->enu.x() + 400 * std::cos(a), nw->enu.y() + 400 * std::sin(a));
    auto [p, q] = leg(far, nw->enu);
    bool blocked = false;
    for (const auto& c : w->volumes_crossed(p, q)) {
      blocked = blocked || w->volumes()[c.index].kind != world::VolumeKind::own_operating;
    }
    EXPECT_TRUE(blocked) << "approach from bearing " << k * 5;
  }
  // EAST: the stored route crosses nothing.
  const auto* east = w->find_site("EAST");
  ASSERT_NE(east, nullptr);
  const auto& route = east->routes[0].points;
  for (std::size_t i = 0; i + 1 <= route.size(); ++i) {
    const world::Point2 to = i + 1 < route.size() ? route[i + 1].enu : east->enu;
    auto [a, b] = leg(route[i].enu, to);
    for (const auto& c : w->volumes_crossed(a, b)) {
      EXPECT_EQ(w->volumes()[c.index].kind, world::VolumeKind::own_operating);
    }
    EXPECT_TRUE(w->fences_crossed(a, b).empty());
  }
}

}  // namespace
}  // namespace haven::io
