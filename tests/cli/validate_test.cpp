// `haven validate`: exit 0 for a plan the DM emitted, 1 with each violation for a plan made
// unsafe on purpose, 2 for unreadable input.
#include "tests/cli/run_haven.hpp"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

std::vector<std::string> world_args() {
  return {"--world",
          source_path("examples/s1000/world/field.geojson"),
          source_path("examples/s1000/world/fence.geojson"),
          source_path("examples/s1000/world/others.f3548.json"),
          "--aircraft",
          source_path("examples/s1000/aircraft.yaml"),
          "--model",
          source_path("examples/s1000/model.fml.yaml"),
          "--health",
          source_path("examples/s1000/health/lidar_bad.json")};
}

std::string emitted_plan() {
  std::vector<std::string> a = {"plan",
                                "--mission",
                                source_path("examples/s1000/mission.plan"),
                                "--state",
                                source_path("examples/s1000/states/lidar_bad.json"),
                                "--json"};
  for (auto& s : world_args()) a.push_back(s);
  auto r = run_haven(a);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.out;
}

RunResult validate(const std::string& plan_path) {
  std::vector<std::string> a = {"validate", "--plan", plan_path};
  for (auto& s : world_args()) a.push_back(s);
  return run_haven(a);
}

TEST(ValidateCli, TheEmittedPlanIsSafe) {
  TempDir dir;
  auto r = validate(dir.write("plan.json", emitted_plan()));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("safe"), std::string::npos);
}

TEST(ValidateCli, APlanThroughTheOthersVolumeIsUnsafe) {
  TempDir dir;
  auto plan = nlohmann::json::parse(emitted_plan());
  // Send the approach through the yellow aircraft's volume (south of the north-west pad).
  auto& steps = plan["steps"];
  ASSERT_GE(steps.size(), 2u);
  nlohmann::json detour = steps[steps.size() - 2];
  detour.erase("lat");
  detour.erase("lon");
  detour["east_m"] = -200.0;
  detour["north_m"] = 165.0;
  steps.insert(steps.end() - 2, detour);
  auto r = validate(dir.write("bad.json", plan.dump()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("reserved_volume"), std::string::npos) << r.out;
}

TEST(ValidateCli, TooLittleChargeIsUnsafe) {
  TempDir dir;
  auto plan = nlohmann::json::parse(emitted_plan());
  plan["start"]["soc_fraction"] = 0.2;
  plan["start"]["soc_pessimistic"] = 0.2;
  auto r = validate(dir.write("bad.json", plan.dump()));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_TRUE(r.out.find("soc_reserve") != std::string::npos ||
              r.out.find("landing_reserve") != std::string::npos)
      << r.out;
}

TEST(ValidateCli, UnreadablePlanIsExitTwo) {
  TempDir dir;
  EXPECT_EQ(validate(dir.file("missing.json")).exit_code, 2);
  EXPECT_EQ(validate(dir.write("junk.json", "{\"format\": ")).exit_code, 2);
}

}  // namespace
}  // namespace haven::testing
