// `haven world …` from the outside: exit codes, output, files.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> s1000_sources() {
  return {source_path("examples/s1000/world/field.geojson"),
          source_path("examples/s1000/world/fence.geojson"),
          source_path("examples/s1000/world/others.f3548.json"),
          source_path("examples/s1000/mission.plan")};
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(WorldCli, ImportsTheS1000WorldAndShowsIt) {
  TempDir dir;
  const std::string db = dir.file("w.sqlite");
  std::vector<std::string> args{"world", "import", "--db", db};
  for (const auto& s : s1000_sources()) args.push_back(s);
  auto r = run_haven(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out,
              HasSubstr("imported 10 waypoints, 1 plans, 3 landing sites, 5 volumes, 2 geofences"));
  r = run_haven({"world", "show", "--db", db, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "s1000-ames");
  EXPECT_EQ(j["landing_sites"].size(), 3u);
  EXPECT_EQ(j["plans"][0]["allow_shortcuts"], false);
  r = run_haven({"world", "show", "--db", db});
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("geofence fence [keep out] south fence: polygon 4 vertices, "
                               "crossing needs precision_altitude"));
}

TEST(WorldCli, ExportRoundTripsThroughGeoJsonPlanAndWpl) {
  TempDir dir;
  const std::string db = dir.file("w.sqlite");
  std::vector<std::string> args{"world", "import", "--db", db};
  for (const auto& s : s1000_sources()) args.push_back(s);
  ASSERT_EQ(run_haven(args).exit_code, 0);
  auto r = run_haven({"world", "export", "--db", db, "--geojson", dir.file("w.geojson"), "--plan",
                      dir.file("m.plan"), "--wpl", dir.file("m.waypoints")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string db2 = dir.file("again.sqlite");
  r = run_haven({"world", "import", "--db", db2, dir.file("w.geojson")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto a = run_haven({"world", "show", "--db", db, "--json"});
  auto b = run_haven({"world", "show", "--db", db2, "--json"});
  EXPECT_EQ(a.out, b.out);  // the same world, byte for byte in its JSON summary
  const auto plan = nlohmann::json::parse(read(dir.file("m.plan")));
  EXPECT_EQ(plan["fileType"], "Plan");
  EXPECT_EQ(plan["geoFence"]["polygons"].size(), 2u);
  EXPECT_EQ(read(dir.file("m.waypoints")).substr(0, 12), "QGC WPL 110\r");
  // Deterministic: exporting again gives the same bytes.
  ASSERT_EQ(
      run_haven({"world", "export", "--db", db2, "--geojson", dir.file("w2.geojson")}).exit_code,
      0);
  EXPECT_EQ(read(dir.file("w.geojson")), read(dir.file("w2.geojson")));
}

TEST(WorldCli, QueriesVolumesAndSites) {
  TempDir dir;
  const std::string db = dir.file("w.sqlite");
  std::vector<std::string> args{"world", "import", "--db", db};
  for (const auto& s : s1000_sources()) args.push_back(s);
  ASSERT_EQ(run_haven(args).exit_code, 0);
  // Home at 14 m AMSL (4 m AGL) is inside the blue volume.
  auto r = run_haven({"world", "query", "--db", db, "--at", "37.4122,-122.0556,14", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["volumes"].size(), 1u);
  EXPECT_EQ(j["volumes"][0]["id"], "blue");
  EXPECT_DOUBLE_EQ(j["alt_agl_m"].get<double>(), 4.0);
  r = run_haven(
      {"world", "query", "--db", db, "--near", "37.4122,-122.0556", "--radius", "300", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 1u);  // SOUTH (158 m); NORTHWEST (316 m) and EAST (424 m) are farther
  EXPECT_EQ(j[0]["id"], "SOUTH");
  r = run_haven(
      {"world", "query", "--db", db, "--at", "37.4122,-122.0556,14,2025-06-01T10:00:00Z"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("in volume blue [own_operating]"));
}

TEST(WorldCli, FailedImportChangesNothingAndReportsPlaces) {
  TempDir dir;
  const std::string db = dir.file("w.sqlite");
  ASSERT_EQ(
      run_haven({"world", "import", "--db", db, source_path("examples/s1000/world/field.geojson")})
          .exit_code,
      0);
  const auto before = run_haven({"world", "show", "--db", db, "--json"}).out;
  const std::string bad = dir.write("bad.geojson", R"({"type": "FeatureCollection", "features": [
  {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]]},
   "properties": {"kind": "no_fly", "id": "bow"}}]})");
  auto r = run_haven(
      {"world", "import", "--db", db, source_path("examples/s1000/world/fence.geojson"), bad});
  EXPECT_EQ(r.exit_code, 1);  // read, judged invalid
  EXPECT_THAT(r.err, HasSubstr("bad.geojson:2:3: error: volume 'bow': the polygon is not valid"));
  EXPECT_EQ(run_haven({"world", "show", "--db", db, "--json"}).out, before);
  const std::string broken = dir.write("broken.plan", "{\"fileType\": \"Plan\",");
  r = run_haven({"world", "import", "--db", db, broken});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("broken.plan:1:21: error:"));
  EXPECT_EQ(run_haven({"world", "show", "--db", db, "--json"}).out, before);
}

TEST(WorldCli, UsageErrors) {
  TempDir dir;
  auto r = run_haven({"world", "show", "--db", dir.file("missing.sqlite")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("no such database"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("missing.sqlite")));
  r = run_haven({"world", "import", "--db", dir.file("w.sqlite"), "--as", "geojsn",
                 source_path("examples/s1000/mission.plan")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("did you mean 'geojson'?"));
  ASSERT_EQ(run_haven({"world", "import", "--db", dir.file("w.sqlite"),
                       source_path("examples/s1000/mission.plan")})
                .exit_code,
            0);
  r = run_haven({"world", "query", "--db", dir.file("w.sqlite"), "--at", "north"});
  EXPECT_EQ(r.exit_code, 2);
  r = run_haven({"world", "export", "--db", dir.file("w.sqlite")});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace haven::testing
