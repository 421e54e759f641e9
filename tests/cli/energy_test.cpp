#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;

const std::string kAircraft = "examples/s1000/aircraft.yaml";

TEST(EnergyCli, AShortHoverIsSafeInBothRuns) {
  TempDir dir;
  const std::string profile = dir.write("hover.csv", "t_s,power_w\n0,1500\n60,1500\n");
  auto r = run_haven({"energy", "--aircraft", source_path(kAircraft), "--profile", profile});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("nominal run (safe)"));
  EXPECT_THAT(r.out, HasSubstr("pessimistic run (safe)"));
  EXPECT_THAT(r.out, HasSubstr("first event: none"));
}

TEST(EnergyCli, ALongFlightFailsThePessimisticRunAndNamesTheFirstEvent) {
  TempDir dir;
  const std::string profile =
      dir.write("long.csv", "t_s,speed_mps,climb_mps,wind_mps\n0,5,0,2\n1000,0,0,0\n");
  auto r =
      run_haven({"energy", "--aircraft", source_path(kAircraft), "--profile", profile, "--json"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["aircraft"], "S1000+");
  EXPECT_EQ(j["profile_form"], "kinematic");
  EXPECT_FALSE(j["safe"].get<bool>());
  const auto& pess = j["runs"]["pessimistic"];
  const auto& nom = j["runs"]["nominal"];
  ASSERT_FALSE(pess["first_event"].is_null());
  EXPECT_EQ(pess["first_event"]["kind"], "reserve");
  EXPECT_LT(pess["end_soc"].get<double>(), nom["end_soc"].get<double>());
  EXPECT_LT(pess["min_voltage_v"].get<double>(), nom["min_voltage_v"].get<double>());
  // One sample a second plus the boundaries; SoC never rises.
  const auto& samples = nom["samples"];
  ASSERT_GE(samples.size(), 1001u);
  for (std::size_t i = 1; i < samples.size(); ++i)
    EXPECT_LE(samples[i][1].get<double>(), samples[i - 1][1].get<double>());
  if (!nom["first_event"].is_null()) {
    EXPECT_GT(pess["first_event"]["t_s"].get<double>(), 0.0);
  }
  EXPECT_LE(pess["first_event"]["t_s"].get<double>(),
            nom["first_event"].is_null() ? 1e9 : nom["first_event"]["t_s"].get<double>());
}

TEST(EnergyCli, TheSameInputGivesTheSameBytes) {
  const std::vector<std::string> args = {"energy",
                                         "--aircraft",
                                         source_path(kAircraft),
                                         "--profile",
                                         source_path("examples/s1000/profiles/survey_power.csv"),
                                         "--json"};
  auto a = run_haven(args);
  auto b = run_haven(args);
  EXPECT_NE(a.exit_code, 2) << a.err;
  EXPECT_EQ(a.out, b.out);
}

TEST(EnergyCli, ABadProfileIsALocatedErrorAndExitTwo) {
  TempDir dir;
  const std::string profile = dir.write("bad.csv", "t_s,power_w\n0,1500\n10,lots\n");
  auto r = run_haven({"energy", "--aircraft", source_path(kAircraft), "--profile", profile});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err,
              HasSubstr("bad.csv:3:4: error: power_w: expected a finite number, got 'lots'"));
  EXPECT_TRUE(r.out.empty());
}

TEST(EnergyCli, ABadAircraftIsALocatedErrorAndExitTwo) {
  TempDir dir;
  const std::string aircraft = dir.write("a.yaml", "name: x\nmass_kg: heavy\n");
  const std::string profile = dir.write("p.csv", "t_s,power_w\n0,1500\n10,0\n");
  auto r = run_haven({"energy", "--aircraft", aircraft, "--profile", profile});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("a.yaml:2:10: error: aircraft.mass_kg must be a finite number"));
  auto missing = run_haven({"energy", "--aircraft", dir.file("none.yaml"), "--profile", profile});
  EXPECT_EQ(missing.exit_code, 2);
  auto usage = run_haven({"energy", "--aircraft", source_path(kAircraft)});
  EXPECT_EQ(usage.exit_code, 2);
}

TEST(EnergyCli, WritesTheOutputFileAtomically) {
  TempDir dir;
  const std::string profile = dir.write("hover.csv", "t_s,power_w\n0,1500\n30,1500\n");
  auto r = run_haven({"energy", "--aircraft", source_path(kAircraft), "--profile", profile,
                      "--json", "-o", dir.file("out.json")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_TRUE(std::filesystem::exists(dir.file("out.json")));
}

}  // namespace
}  // namespace haven::testing
