#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;

double first_time(const nlohmann::json& events, const std::string& kind,
                  const std::string& text_part = "") {
  for (const auto& e : events)
    if (e["kind"] == kind && e["text"].get<std::string>().find(text_part) != std::string::npos)
      return e["t_s"].get<double>();
  return -1;
}

// The paper's Section 6 flight in closed loop: the LIDAR sticks at 120 s; what follows comes out
// of the monitors, the diagnosis and the Decision Maker over the S1000 model and world.
TEST(Simulate, CaseStudyDetectsTheAltitudeFaultAndDivertsToTheEastPad) {
  auto r = run_haven({"simulate", source_path("examples/s1000/scenario.yaml"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& events = j["events"];
  const double fault = first_time(events, "fault_injected", "lidar");
  const double alarm = first_time(events, "test_failed", "tests.alt_consistency");
  const double ambiguity = first_time(events, "ambiguity", "autopilot.lidar.stuck");
  const double landed = first_time(events, "landed");
  EXPECT_DOUBLE_EQ(fault, 120.0);
  // The alarm comes a few seconds after the fault (persistence of 3 samples at 1 Hz), not before.
  EXPECT_GT(alarm, fault);
  EXPECT_LT(alarm, fault + 15);
  EXPECT_GE(ambiguity, alarm);
  EXPECT_THAT(events.dump(), HasSubstr("autopilot.baro.drift"));
  EXPECT_THAT(events.dump(), HasSubstr("autopilot.gps.alt_error"));
  // Nothing fails before the fault.
  EXPECT_GE(first_time(events, "test_failed"), fault);
  // The third pad: the south one is behind the fence, the north-west one behind the others'
  // volumes.
  EXPECT_EQ(j["outcome"], "diverted");
  EXPECT_EQ(j["site"], "EAST");
  EXPECT_GT(landed, ambiguity);
  // Landed on the pad (420 m east, 60 m north of home) with charge to spare.
  EXPECT_NEAR(j["final_position"]["east_m"].get<double>(), 420, 3);
  EXPECT_NEAR(j["final_position"]["north_m"].get<double>(), 60, 3);
  EXPECT_GT(j["final_soc"].get<double>(), 0.3);
}

TEST(Simulate, SameScenarioAndSeedGiveTheSameBytes) {
  const auto a = run_haven({"simulate", source_path("examples/s1000/scenario.yaml"), "--json"});
  const auto b = run_haven({"simulate", source_path("examples/s1000/scenario.yaml"), "--json"});
  ASSERT_EQ(a.exit_code, 0);
  EXPECT_EQ(a.out, b.out);
}

TEST(Simulate, WithoutAFaultTheSurveyIsFlownToTheEnd) {
  TempDir dir;
  const std::string s1000 = source_path("examples/s1000");
  const auto scenario = dir.write(
      "nominal.yaml", "scenario: 1\nmodel: " + s1000 + "/model.fml.yaml\nmonitors: " + s1000 +
                          "/monitors.c2po\nworld: [" + s1000 + "/world/field.geojson, " + s1000 +
                          "/world/fence.geojson, " + s1000 + "/world/others.f3548.json, " + s1000 +
                          "/mission.plan]\naircraft: " + s1000 + "/aircraft.yaml\n");
  auto r = run_haven({"simulate", scenario, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "mission_complete");
  EXPECT_LT(first_time(j["events"], "test_failed"), 0);
}

TEST(Simulate, ABadScenarioIsALocatedUsageError) {
  TempDir dir;
  const auto scenario = dir.write("bad.yaml", "scenario: 1\nmodel: m.yaml\nmonitorz: x\n");
  auto r = run_haven({"simulate", scenario});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml:3:1: error: unknown key 'monitorz'"));
}

}  // namespace
}  // namespace haven::testing
