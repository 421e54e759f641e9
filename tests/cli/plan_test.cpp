// `haven plan` on the S1000 case study (examples/s1000): the paper's Section 6 from the files.
#include <fstream>
#include <sstream>

#include "tests/cli/run_haven.hpp"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

std::vector<std::string> args(const std::string& state, const std::string& health,
                              bool fence = true, bool others = true) {
  std::vector<std::string> a = {"plan", "--model", source_path("examples/s1000/model.fml.yaml"),
                                "--world", source_path("examples/s1000/world/field.geojson")};
  if (fence) a.push_back(source_path("examples/s1000/world/fence.geojson"));
  if (others) a.push_back(source_path("examples/s1000/world/others.f3548.json"));
  for (const std::string& s : std::vector<std::string>{
           "--mission", source_path("examples/s1000/mission.plan"), std::string("--state"),
           source_path("examples/s1000/states/" + state + ".json"), std::string("--health"),
           source_path("examples/s1000/health/" + health + ".json"), std::string("--aircraft"),
           source_path("examples/s1000/aircraft.yaml"), std::string("--json")})
    a.push_back(s);
  return a;
}

nlohmann::json plan_of(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const nlohmann::json* da_node(const nlohmann::json& trace, const std::string& site) {
  for (const auto& n : trace["nodes"])
    if (n["schema"] == "DA" && n["args"].value("site", "") == site) return &n;
  return nullptr;
}

TEST(PlanCli, WithTheAltitudeAmbiguityThePlanStartsWithTheAltitudeCheck) {
  auto p = plan_of(run_haven(args("ambiguity", "ambiguity")));
  ASSERT_FALSE(p["schemas"].empty());
  EXPECT_EQ(p["schemas"][0], "AD");
  EXPECT_EQ(p["steps"][0]["kind"], "maneuver");
  EXPECT_EQ(p["steps"][0]["label"], "altitude_check");
  EXPECT_TRUE(p["validated"].get<bool>());
}

TEST(PlanCli, WithLidarBadItDivertsToTheThirdPadAndTheTraceSaysWhy) {
  TempDir dir;
  auto a = args("lidar_bad", "lidar_bad");
  for (const std::string& s : std::vector<std::string>{
           "--trace-json", dir.file("trace.json"), std::string("--trace-dot"), dir.file("tree.dot"),
           std::string("--geojson"), dir.file("routes.geojson"), std::string("--qgc"),
           dir.file("plan.plan")})
    a.push_back(s);
  auto p = plan_of(run_haven(a));
  EXPECT_EQ(p["terminal"], "divert");
  EXPECT_EQ(p["site"], "EAST");
  EXPECT_TRUE(p["validated"].get<bool>());
  const auto trace = nlohmann::json::parse(read(dir.file("trace.json")));
  bool fp = false, r = false, s = false;
  for (const auto& n : trace["nodes"]) {
    if (n["schema"] == "FP") fp = n["verdict"] == "not_applicable";
    if (n["schema"] == "R") r = n["verdict"] != "accepted" && n["verdict"] != "chosen";
    if (n["schema"] == "S") s = n["verdict"] == "not_applicable";
  }
  EXPECT_TRUE(fp && r && s);
  const auto* south = da_node(trace, "SOUTH");
  ASSERT_NE(south, nullptr);
  EXPECT_EQ((*south)["rejection"]["check"], "fence");
  const auto* nw = da_node(trace, "NORTHWEST");
  ASSERT_NE(nw, nullptr);
  EXPECT_EQ((*nw)["rejection"]["check"], "reserved_volume");
  // Figure 7 and 8B.
  const std::string dot = read(dir.file("tree.dot"));
  EXPECT_NE(dot.find("digraph search"), std::string::npos);
  const auto geo = nlohmann::json::parse(read(dir.file("routes.geojson")));
  EXPECT_EQ(geo["type"], "FeatureCollection");
  EXPECT_GE(geo["features"].size(), 3u);
  // The QGC .plan carries every key QGroundControl's loader requires (formats.md §1).
  const auto qgc = nlohmann::json::parse(read(dir.file("plan.plan")));
  EXPECT_EQ(qgc["fileType"], "Plan");
  EXPECT_EQ(qgc["version"], 1);
  for (const char* key : {"groundStation", "mission", "geoFence", "rallyPoints"})
    EXPECT_TRUE(qgc.contains(key)) << key;
  for (const char* key : {"version", "firmwareType", "items", "plannedHomePosition"})
    EXPECT_TRUE(qgc["mission"].contains(key)) << key;
  bool land = false;
  for (const auto& item : qgc["mission"]["items"]) {
    EXPECT_EQ(item["params"].size(), 7u);
    land = land || item["command"] == 21;
  }
  EXPECT_TRUE(land);
}

TEST(PlanCli, WithoutTheFenceItTakesTheSouthPad) {
  auto p = plan_of(run_haven(args("lidar_bad", "lidar_bad", false, true)));
  EXPECT_EQ(p["site"], "SOUTH");
}

TEST(PlanCli, WithoutTheOtherAircraftItTakesTheNorthWestPad) {
  auto p = plan_of(run_haven(args("lidar_bad", "lidar_bad", true, false)));
  EXPECT_EQ(p["site"], "NORTHWEST");
}

// 27 % left: no pad within reach with the reserves, but enough to land where it is (no
// missed-approach allowance there).
TEST(PlanCli, TooLittleBatteryLandsImmediately) {
  auto p = plan_of(run_haven(args("low_battery", "lidar_bad")));
  EXPECT_EQ(p["terminal"], "land_now");
  EXPECT_EQ(p["schemas"], nlohmann::json::array({"LI"}));
  EXPECT_TRUE(p["validated"].get<bool>());
}

TEST(PlanCli, AnEmptyBatteryMeansParachute) {
  auto p = plan_of(run_haven(args("empty_battery", "lidar_bad")));
  EXPECT_EQ(p["terminal"], "parachute");
}

TEST(PlanCli, HealthyAircraftGoesOnWithTheSurvey) {
  auto p = plan_of(run_haven(args("lidar_bad", "nominal")));
  EXPECT_EQ(p["terminal"], "mission_complete");
  EXPECT_EQ(p["schemas"][0], "FP");
}

TEST(PlanCli, BestModeGivesAValidatedPlanToo) {
  auto a = args("lidar_bad", "lidar_bad");
  a.push_back("--search");
  a.push_back("best");
  auto p = plan_of(run_haven(a));
  EXPECT_EQ(p["terminal"], "divert");
  EXPECT_TRUE(p["validated"].get<bool>());
}

TEST(PlanCli, TheSameInputsGiveTheSameBytes) {
  EXPECT_EQ(run_haven(args("lidar_bad", "lidar_bad")).out,
            run_haven(args("lidar_bad", "lidar_bad")).out);
}

TEST(PlanCli, BadStateIsALocatedErrorWithExitTwo) {
  TempDir dir;
  const auto state =
      dir.write("state.json",
                "{\n  \"position\": {\"lat\": 37.4, \"lon\": -122},\n  \"alt_agl_m\": 4,\n  "
                "\"t_s\": 0,\n  \"soc_fraction\": 1.5,\n  \"sco\": 1\n}\n");
  auto a = args("lidar_bad", "lidar_bad");
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] == "--state") a[i + 1] = state;
  auto r = run_haven(a);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("state.json:5:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("soc_fraction"), std::string::npos);
  EXPECT_NE(r.err.find("unknown key 'sco'"), std::string::npos);
}

TEST(PlanCli, UnknownFaultInHealthIsAnError) {
  TempDir dir;
  const auto health = dir.write("health.json", R"({"faults": {"autopilot.lidar.stuk": "BAD"}})");
  auto a = args("lidar_bad", "lidar_bad");
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] == "--health") a[i + 1] = health;
  auto r = run_haven(a);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("did you mean"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace haven::testing
