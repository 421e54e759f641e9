// `haven diagnose` from the outside: exit codes, messages, the S1000 case study.
#include <algorithm>
#include <fstream>
#include <iterator>

#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kModel = source_path("examples/s1000/model.fml.yaml");

std::string label_of(const nlohmann::json& j, const std::string& fault) {
  for (const auto& f : j["faults"])
    if (f["id"] == fault) return f["label"];
  return "<missing>";
}

TEST(Diagnose, AltitudeAlarmOffersTheAltitudeCheck) {
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests",
                            source_path("examples/s1000/results/lidar_alarm.json"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["mode"], "auto");
  ASSERT_EQ(j["groups"].size(), 1u);
  const auto& g = j["groups"][0];
  EXPECT_EQ(g["faults"].size(), 3u);
  for (const char* f :
       {"autopilot.lidar.stuck", "autopilot.baro.drift", "autopilot.gps.alt_error"}) {
    EXPECT_NE(std::find(g["faults"].begin(), g["faults"].end(), f), g["faults"].end()) << f;
    EXPECT_EQ(label_of(j, f), "SUSPECT");
  }
  EXPECT_EQ(g["procedures"][0]["id"], "altitude_check");
  EXPECT_EQ(j["recommended_procedure"]["id"], "altitude_check");
}

TEST(Diagnose, AltitudeCheckIsolatesTheLidar) {
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests",
                            source_path("examples/s1000/results/altitude_check.json"), "--active",
                            "altitude_check", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(label_of(j, "autopilot.lidar.stuck"), "BAD");
  EXPECT_EQ(label_of(j, "autopilot.baro.drift"), "GOOD");
  EXPECT_EQ(label_of(j, "autopilot.gps.alt_error"), "GOOD");
  EXPECT_TRUE(j["groups"].empty());
}

TEST(Diagnose, WithoutTheProcedureTheActiveTestsDoNotCount) {
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests",
                            source_path("examples/s1000/results/altitude_check.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("SUSPECT  autopilot.lidar.stuck"));
  EXPECT_THAT(r.out, HasSubstr("Recommended procedure: altitude_check"));
  EXPECT_THAT(r.out, HasSubstr("Ambiguity groups"));
}

TEST(Diagnose, HumanTableListsLabelsGroupsAndDiagnoses) {
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests",
                            source_path("examples/s1000/results/altitude_check.json"), "--active",
                            "altitude_check"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("BAD      autopilot.lidar.stuck"));
  EXPECT_THAT(r.out, HasSubstr("GOOD     autopilot.baro.drift"));
  EXPECT_THAT(r.out, HasSubstr("1. {autopilot.lidar.stuck}"));
  EXPECT_THAT(r.out, HasSubstr("Recommended procedure: none"));
}

TEST(Diagnose, CsvResultsAndOutputFile) {
  TempDir dir;
  const auto tests = dir.write("r.csv", "test,result\ntests.alt_consistency,FAIL\n");
  const auto out = dir.file("d.json");
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", tests,
                            "--json", "--output", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const auto again =
      run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", tests, "--json"});
  std::ifstream in(out);
  const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(written, again.out);  // deterministic, byte for byte
}

TEST(Diagnose, UnknownTestIdIsExit2WithASuggestion) {
  TempDir dir;
  const auto tests = dir.write("r.json", "{\"tests.alt_consistancy\": \"FAIL\"}");
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", tests});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("r.json:1:2: error: unknown test 'tests.alt_consistancy'"));
  EXPECT_THAT(r.err, HasSubstr("did you mean 'tests.alt_consistency'?"));
  EXPECT_TRUE(r.out.empty());
}

TEST(Diagnose, MalformedResultsAreExit2WithLineAndColumn) {
  TempDir dir;
  const auto tests = dir.write("r.csv", "tests.alt_consistency,FAIL\ntests.gps_fix_lost,MAYBE\n");
  const auto r = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", tests});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("r.csv:2:20: error: 'MAYBE' is not a result"));
  const auto json = dir.write("r.json", "{\"tests.alt_consistency\": FAIL}");
  const auto rj = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", json});
  EXPECT_EQ(rj.exit_code, 2);
  EXPECT_THAT(rj.err, HasSubstr("r.json:1:27: error:"));
}

TEST(Diagnose, UnknownModeOrProcedureIsExit2) {
  const std::string tests = source_path("examples/s1000/results/lidar_alarm.json");
  const auto mode = run_haven({"diagnose", "--model", kModel, "--mode", "autp", "--tests", tests});
  EXPECT_EQ(mode.exit_code, 2);
  EXPECT_THAT(mode.err, HasSubstr("unknown mode 'autp'"));
  EXPECT_THAT(mode.err, HasSubstr("did you mean 'auto'?"));
  const auto proc = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--tests", tests,
                               "--active", "altitude_chek"});
  EXPECT_EQ(proc.exit_code, 2);
  EXPECT_THAT(proc.err, HasSubstr("did you mean 'altitude_check'?"));
}

TEST(Diagnose, MissingFilesAndArgumentsAreExit2) {
  const auto missing = run_haven(
      {"diagnose", "--model", kModel, "--mode", "auto", "--tests", "/nonexistent/r.json"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, Not(HasSubstr("internal")));
  const auto no_model =
      run_haven({"diagnose", "--model", "/nonexistent/m.yaml", "--mode", "auto", "--tests",
                 source_path("examples/s1000/results/lidar_alarm.json")});
  EXPECT_EQ(no_model.exit_code, 2);
  const auto no_args = run_haven({"diagnose", "--model", kModel});
  EXPECT_EQ(no_args.exit_code, 2);
}

}  // namespace
}  // namespace haven::testing
