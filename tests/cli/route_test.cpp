#include <fstream>
#include <sstream>

#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;

// A flat world at 37°N, 122°W with one no-fly box of about 88 m x 44 m around the origin.
const char* kWorld = R"({
  "type": "FeatureCollection",
  "haven": {"name": "route-test", "origin": [-122.0, 37.0], "geoidOffset": 0, "homeAmsl": 0,
            "terrainElevation": 0},
  "features": [
    {"type": "Feature",
     "geometry": {"type": "Polygon", "coordinates": [[[-122.0005, 36.9998], [-121.9995, 36.9998],
        [-121.9995, 37.0002], [-122.0005, 37.0002], [-122.0005, 36.9998]]]},
     "properties": {"kind": "no_fly", "id": "block", "name": "block", "uomDimensions": "M",
                    "lowerLimit": 0, "lowerVerticalReference": "AGL"}}
  ]
})";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The box straight across the line: two ways around it, east and west. (Was a bug: Boost's
// point_on_surface put the box's "interior" point on its edge after the ENU projection, which
// turned the homotopy test off, so the second side was taken for the first.)
TEST(RouteCli, GoesAroundTheNoFlyBoxAndOffersTheOtherSide) {
  TempDir dir;
  const std::string world = dir.write("world.geojson", kWorld);
  auto r = run_haven({"route", "--world", world, "--from", "36.999,-122.0", "--to", "37.001,-122.0",
                      "--margin-m", "5", "--alternatives", "1", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "found");
  EXPECT_EQ(j["keep_outs"], nlohmann::json::array({"block"}));
  ASSERT_EQ(j["routes"].size(), 2u);
  const double straight = 2 * 111.0;  // about 0.002 degrees of latitude
  for (const auto& route : j["routes"]) {
    EXPECT_GT(route["length_m"].get<double>(), straight);
    EXPECT_EQ(route["wraps"], nlohmann::json::array({"block"}));
    EXPECT_GE(route["points"].size(), 3u);
  }
  // One passes east, the other west of the box.
  const double e0 = j["routes"][0]["points"][1]["east_m"].get<double>();
  const double e1 = j["routes"][1]["points"][1]["east_m"].get<double>();
  EXPECT_LT(e0 * e1, 0.0);
}

TEST(RouteCli, WritesGeoJsonLineStrings) {
  TempDir dir;
  const std::string world = dir.write("world.geojson", kWorld);
  auto r = run_haven({"route", "--world", world, "--from", "36.999,-122.0", "--to", "37.001,-122.0",
                      "--geojson", dir.file("routes.geojson")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("route 0:"));
  const auto fc = nlohmann::json::parse(slurp(dir.file("routes.geojson")));
  EXPECT_EQ(fc["type"], "FeatureCollection");
  ASSERT_GE(fc["features"].size(), 1u);
  EXPECT_EQ(fc["features"][0]["geometry"]["type"], "LineString");
  EXPECT_EQ(fc["features"][0]["geometry"]["coordinates"][0][0].get<double>(), -122.0);
}

TEST(RouteCli, AGoalInsideTheNoFlyBoxHasNoRouteExitOneWithTheReason) {
  TempDir dir;
  const std::string world = dir.write("world.geojson", kWorld);
  auto r = run_haven({"route", "--world", world, "--from", "36.999,-122.0", "--to", "37.0,-122.0"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("goal is inside keep-out 'block'"));
}

TEST(RouteCli, AboveTheBoxItIsTheStraightLineWhenTheBoxHasACeiling) {
  TempDir dir;
  std::string text = kWorld;
  const std::string key = "\"lowerVerticalReference\": \"AGL\"";
  text.replace(text.find(key), key.size(),
               key + ", \"upperLimit\": 20, \"upperVerticalReference\": \"AGL\"");
  const std::string world = dir.write("world.geojson", text);
  auto r = run_haven({"route", "--world", world, "--from", "36.999,-122.0", "--to", "37.001,-122.0",
                      "--alt-m", "30", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["keep_outs"].empty());
  EXPECT_EQ(j["routes"][0]["points"].size(), 2u);
}

TEST(RouteCli, BadArgumentsAreUsageErrors) {
  TempDir dir;
  const std::string world = dir.write("world.geojson", kWorld);
  EXPECT_EQ(run_haven({"route", "--world", world, "--from", "north", "--to", "37,-122"}).exit_code,
            2);
  EXPECT_EQ(run_haven({"route", "--world", world, "--from", "95,0", "--to", "37,-122"}).exit_code,
            2);
  EXPECT_EQ(run_haven({"route", "--world", world, "--from", "37,-122", "--to", "37.1,-122",
                       "--margin-m", "-3"})
                .exit_code,
            2);
  EXPECT_EQ(run_haven({"route", "--world", dir.file("missing.geojson"), "--from", "37,-122", "--to",
                       "37.1,-122"})
                .exit_code,
            2);
}

}  // namespace
}  // namespace haven::testing
