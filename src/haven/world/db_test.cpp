#include "haven/world/db.hpp"

#include <filesystem>

#include <gtest/gtest.h>
#include <sqlite3.h>

namespace haven::world {
namespace {

using core::AltitudeReference;

constexpr core::LatLon kOrigin{37.4122, -122.0556};

struct TempFile {
  std::filesystem::path path;
  explicit TempFile(const std::string& name)
      : path(std::filesystem::temp_directory_path() /
             (name + "-" + std::to_string(::getpid()) + ".sqlite")) {
    std::filesystem::remove(path);
  }
  ~TempFile() { std::filesystem::remove(path); }
};

WorldData sample() {
  const core::LocalFrame f(kOrigin);
  WorldData d;
  d.name = "sample";
  d.origin = kOrigin;
  d.datum.geoid_offset_m = -32.4;
  d.datum.home_amsl_m = 10;
  d.terrain.flat_elevation_amsl_m = 10;
  d.waypoints.push_back({"W1", f.to_latlon(0, 0), {4, AltitudeReference::agl}, {}, {}, 0});
  d.waypoints.push_back({"W2", f.to_latlon(100, 0), {4, AltitudeReference::agl}, {}, {}, 0});
  FlightPlan plan;
  plan.name = "survey";
  plan.allow_shortcuts = false;
  plan.survey_functions = {"precision_altitude"};
  PlanWaypoint by_name;
  by_name.name = "W1";
  by_name.has_position = false;
  by_name.tags = {"no_skip"};
  plan.waypoints.push_back(by_name);
  PlanWaypoint w2;
  w2.name = "W2";
  w2.position = f.to_latlon(100, 0);
  w2.altitude = {4, AltitudeReference::agl};
  w2.tags = {"survey", "ad_allowed"};
  w2.speed_mps = 3;
  w2.value = 2.5;
  plan.waypoints.push_back(w2);
  d.plans.push_back(plan);
  LandingSite pad;
  pad.id = "EAST";
  pad.name = "helipad east";
  pad.position = f.to_latlon(400, 50);
  pad.elevation_amsl_m = 10;
  pad.routes.push_back({"stored",
                        {{f.to_latlon(150, 100), {15, AltitudeReference::agl}, {}, 0},
                         {f.to_latlon(300, 100), {15, AltitudeReference::agl}, {}, 0}}});
  d.sites.push_back(pad);
  AirspaceVolume v;
  v.id = "yellow";
  v.kind = VolumeKind::reserved_other;
  v.owner = "uss-a";
  v.footprint.ring = {f.to_latlon(-100, 100), f.to_latlon(0, 100), f.to_latlon(0, 200),
                      f.to_latlon(-100, 200)};
  v.band.lower = {-22.4, AltitudeReference::ellipsoid};
  v.band.upper = {120, AltitudeReference::agl};
  v.window = {1.7e9, 1.7e9 + 3600};
  d.volumes.push_back(v);
  Geofence g;
  g.id = "fence";
  g.footprint.shape = Shape::circle;
  g.footprint.center = f.to_latlon(0, -100);
  g.footprint.radius_m = 30;
  g.requires_function = "precision_altitude";
  d.fences.push_back(g);
  Obstacle o;
  o.id = "mast";
  o.footprint.ring = {f.to_latlon(10, 10), f.to_latlon(12, 10), f.to_latlon(12, 12)};
  o.top = {25, AltitudeReference::agl};
  d.obstacles.push_back(o);
  return d;
}

void expect_same(const World& a, const World& b) {
  EXPECT_EQ(a.data().name, b.data().name);
  EXPECT_EQ(a.data().datum, b.data().datum);
  ASSERT_EQ(a.plans().size(), b.plans().size());
  for (std::size_t i = 0; i < a.plans().size(); ++i) {
    const auto& p = a.plans()[i];
    const auto& q = b.plans()[i];
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.allow_shortcuts, q.allow_shortcuts);
    EXPECT_EQ(p.survey_functions, q.survey_functions);
    ASSERT_EQ(p.waypoints.size(), q.waypoints.size());
    for (std::size_t k = 0; k < p.waypoints.size(); ++k) {
      EXPECT_EQ(p.waypoints[k].position, q.waypoints[k].position);
      EXPECT_EQ(p.waypoints[k].altitude, q.waypoints[k].altitude);
      EXPECT_EQ(p.waypoints[k].tags, q.waypoints[k].tags);
      EXPECT_EQ(p.waypoints[k].speed_mps, q.waypoints[k].speed_mps);
      EXPECT_EQ(p.waypoints[k].value, q.waypoints[k].value);
      EXPECT_EQ(p.waypoints[k].alt_amsl_m, q.waypoints[k].alt_amsl_m);
    }
  }
  ASSERT_EQ(a.volumes().size(), b.volumes().size());
  for (std::size_t i = 0; i < a.volumes().size(); ++i) {
    EXPECT_EQ(a.volumes()[i].id, b.volumes()[i].id);
    EXPECT_EQ(a.volumes()[i].footprint.ring, b.volumes()[i].footprint.ring);
    EXPECT_EQ(a.volumes()[i].band.lower, b.volumes()[i].band.lower);
    EXPECT_EQ(a.volumes()[i].band.upper, b.volumes()[i].band.upper);
    EXPECT_EQ(a.volumes()[i].window, b.volumes()[i].window);
    EXPECT_EQ(a.volumes()[i].owner, b.volumes()[i].owner);
  }
  ASSERT_EQ(a.sites().size(), b.sites().size());
  for (std::size_t i = 0; i < a.sites().size(); ++i) {
    EXPECT_EQ(a.sites()[i].position, b.sites()[i].position);
    ASSERT_EQ(a.sites()[i].routes.size(), b.sites()[i].routes.size());
    EXPECT_EQ(a.sites()[i].routes[0].points.size(), b.sites()[i].routes[0].points.size());
  }
  ASSERT_EQ(a.fences().size(), b.fences().size());
  EXPECT_EQ(a.fences()[0].requires_function, b.fences()[0].requires_function);
  EXPECT_EQ(a.fences()[0].footprint.radius_m, b.fences()[0].footprint.radius_m);
  ASSERT_EQ(a.obstacles().size(), b.obstacles().size());
  EXPECT_EQ(a.obstacles()[0].top_amsl_m, b.obstacles()[0].top_amsl_m);
  EXPECT_EQ(a.terrain().data().tiles.size(), b.terrain().data().tiles.size());
}

TEST(Database, NewDatabaseHasTheLatestSchema) {
  auto db = Database::open(":memory:");
  ASSERT_TRUE(db.has_value()) << db.error().message;
  EXPECT_EQ(db->schema_version(), Database::kSchemaVersion);
  auto w = db->load();
  ASSERT_TRUE(w.has_value());
  EXPECT_TRUE(w->volumes().empty());
}

TEST(Database, ReopenedFileGivesTheSameWorld) {
  TempFile file("haven-db-reopen");
  const auto expected = World::build(sample());
  ASSERT_TRUE(expected.has_value()) << expected.error().details.format_all();
  {
    auto db = Database::open(file.path);
    ASSERT_TRUE(db.has_value());
    auto ok = db->import(sample());
    ASSERT_TRUE(ok.has_value()) << ok.error().message << ok.error().details.format_all();
  }
  auto db = Database::open(file.path);
  ASSERT_TRUE(db.has_value());
  auto w = db->load();
  ASSERT_TRUE(w.has_value()) << w.error().message;
  expect_same(*expected, *w);
  auto wp = db->find_waypoint("W2");
  ASSERT_TRUE(wp.has_value());
  ASSERT_TRUE(wp->has_value());
  EXPECT_EQ((*wp)->position, sample().waypoints[1].position);
  EXPECT_FALSE(db->find_waypoint("W9")->has_value());
}

TEST(Database, FailedImportLeavesTheDatabaseAsItWas) {
  TempFile file("haven-db-fail");
  auto db = Database::open(file.path);
  ASSERT_TRUE(db.has_value());
  ASSERT_TRUE(db->import(sample()).has_value());
  const auto before = db->load();
  ASSERT_TRUE(before.has_value());
  // A batch with good entities and one bad one (upside-down volume, unknown waypoint name).
  WorldData bad;
  AirspaceVolume ok_volume = sample().volumes[0];
  ok_volume.id = "orange";
  bad.volumes.push_back(ok_volume);
  AirspaceVolume upside = ok_volume;
  upside.id = "upside";
  upside.band.lower = {200, AltitudeReference::amsl};
  upside.band.upper = {100, AltitudeReference::amsl};
  bad.volumes.push_back(upside);
  FlightPlan p;
  p.name = "other";
  PlanWaypoint w;
  w.name = "nowhere";
  w.has_position = false;
  p.waypoints.push_back(w);
  bad.plans.push_back(p);
  bad.name = "renamed";
  auto r = db->import(bad);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, core::ErrorKind::invalid);
  EXPECT_EQ(r.error().details.error_count(), 2u) << r.error().details.format_all();
  const auto after = db->load();
  ASSERT_TRUE(after.has_value());
  expect_same(*before, *after);
  EXPECT_EQ(after->volumes().size(), 1u);
  // Reopening shows the same.
  auto again = Database::open(file.path);
  ASSERT_TRUE(again.has_value());
  expect_same(*before, *again->load());
}

TEST(Database, ImportReplacesEntitiesWithTheSameKey) {
  auto db = Database::open(":memory:");
  ASSERT_TRUE(db.has_value());
  ASSERT_TRUE(db->import(sample()).has_value());
  WorldData update;
  AirspaceVolume v = sample().volumes[0];
  v.owner = "uss-b";
  update.volumes.push_back(v);
  ASSERT_TRUE(db->import(update).has_value());
  auto w = db->load();
  ASSERT_TRUE(w.has_value());
  ASSERT_EQ(w->volumes().size(), 1u);
  EXPECT_EQ(w->volumes()[0].owner, "uss-b");
  auto ids = db->volume_ids_in_box({37.40, -122.07}, {37.43, -122.04});
  ASSERT_TRUE(ids.has_value());
  EXPECT_EQ(*ids, std::vector<std::string>{"yellow"});
  EXPECT_TRUE(db->volume_ids_in_box({10, 10}, {11, 11})->empty());
  // Re-importing the same data is idempotent.
  ASSERT_TRUE(db->import(sample()).has_value());
  EXPECT_EQ(db->load()->plans().size(), 1u);
}

TEST(Database, MigratesVersionOneFilesInPlace) {
  TempFile file("haven-db-migrate");
  {
    auto v1 = Database::open_at_version(file.path, 1);
    ASSERT_TRUE(v1.has_value()) << v1.error().message;
    EXPECT_EQ(v1->schema_version(), 1);
  }
  // A version-1 file written by hand: one volume, no R*Tree yet.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file.path.c_str(), &raw), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(raw,
                         "INSERT INTO volumes(id, name, kind, owner, shape, ring, center_lat, "
                         "center_lon, radius_m, lower_m, lower_ref, upper_m, upper_ref, t_start, "
                         "t_end, min_lat, max_lat, min_lon, max_lon) VALUES ('c', '', "
                         "'no_fly', '', 'circle', NULL, 37.41, -122.05, 50, 0, 'AGL', NULL, "
                         "'AMSL', NULL, NULL, 37.4095, 37.4105, -122.0506, -122.0494)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(raw);
  sqlite3_close(raw);
  auto db = Database::open(file.path);
  ASSERT_TRUE(db.has_value()) << db.error().message;
  EXPECT_EQ(db->schema_version(), 2);
  auto ids = db->volume_ids_in_box({37.40, -122.06}, {37.42, -122.04});
  ASSERT_TRUE(ids.has_value());
  EXPECT_EQ(*ids, std::vector<std::string>{"c"});
  auto w = db->load();
  ASSERT_TRUE(w.has_value()) << w.error().details.format_all();
  ASSERT_EQ(w->volumes().size(), 1u);
  EXPECT_EQ(w->volumes()[0].kind, VolumeKind::no_fly);
  EXPECT_TRUE(std::isinf(w->volumes()[0].band.upper_amsl_m));
}

TEST(Database, RefusesNewerSchemasAndNonDatabases) {
  TempFile file("haven-db-newer");
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file.path.c_str(), &raw), SQLITE_OK);
  sqlite3_exec(raw, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
  sqlite3_close(raw);
  auto db = Database::open(file.path);
  ASSERT_FALSE(db.has_value());
  EXPECT_NE(db.error().message.find("newer"), std::string::npos);

  TempFile text("haven-db-text");
  {
    std::FILE* f = std::fopen(text.path.c_str(), "w");
    std::fputs("this is not a database, just text long enough to have a header\n", f);
    std::fclose(f);
  }
  EXPECT_FALSE(Database::open(text.path).has_value());
}

TEST(Database, StoresTerrainTiles) {
  auto db = Database::open(":memory:");
  ASSERT_TRUE(db.has_value());
  WorldData d = sample();
  SrtmTile t;
  t.sw_lat_deg = 37;
  t.sw_lon_deg = -123;
  t.samples_per_side = 1201;
  auto h = std::make_shared<std::vector<std::int16_t>>(1201 * 1201, 7);
  (*h)[5] = -32768;
  t.heights_m = h;
  d.terrain.tiles.push_back(t);
  ASSERT_TRUE(db->import(d).has_value());
  auto w = db->load();
  ASSERT_TRUE(w.has_value());
  ASSERT_EQ(w->terrain().data().tiles.size(), 1u);
  EXPECT_TRUE(w->terrain().data().tiles[0] == t);
  EXPECT_DOUBLE_EQ(w->terrain_amsl_m(kOrigin), 7.0);
}

}  // namespace
}  // namespace haven::world
