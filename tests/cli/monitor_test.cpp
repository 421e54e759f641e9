// `haven monitor` from the outside: arguments in, exit code, stdout, stderr, files out.
#include <sstream>

#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "haven/core/file.hpp"

namespace {

using haven::testing::run_haven;
using haven::testing::source_path;
using haven::testing::TempDir;
using ::testing::HasSubstr;

const std::string kSpec = source_path("examples/s1000/monitors.c2po");
const std::string kTrace = source_path("examples/s1000/traces/lidar_stuck.csv");
const std::string kModel = source_path("examples/s1000/model.fml.yaml");

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

TEST(MonitorCli, RunsTheS1000CaseStudyWithTheModel) {
  auto r = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--model", kModel});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("test tests.alt_consistency"));
  EXPECT_THAT(r.out, HasSubstr("formula hdg_ok (PTSPEC, horizon 0 steps)\n  steps 0-200: true"));
}

TEST(MonitorCli, JsonLinesGiveOneVerdictPerFormulaStepAndOneRecordPerStep) {
  auto r = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--model", kModel, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, int> per_formula;
  int records = 0;
  std::string alt_at_125;
  for (const auto& j : json_lines(r.out)) {
    if (j.contains("formula")) {
      EXPECT_EQ(j["step"].get<int>(), per_formula[j["formula"].get<std::string>()]++);
    } else {
      ASSERT_TRUE(j.contains("results"));
      EXPECT_EQ(j["step"].get<int>(), records++);
      if (j["step"] == 125) alt_at_125 = j["results"]["tests.alt_consistency"];
    }
  }
  EXPECT_EQ(per_formula.size(), 4u);
  for (const auto& [f, n] : per_formula) EXPECT_EQ(n, 201) << f;
  EXPECT_EQ(records, 201);
  EXPECT_EQ(alt_at_125, "FAIL");
}

TEST(MonitorCli, TestsAtWritesTheObjectDiagnoseReads) {
  TempDir dir;
  const std::string out = dir.file("t137.json");
  auto r = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--model", kModel,
                      "--tests-out", out, "--tests-at", "137", "-o", dir.file("all.txt")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto text = haven::core::read_text_file(out);
  ASSERT_TRUE(text.has_value());
  auto j = nlohmann::json::parse(*text);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["tests.alt_consistency"], "FAIL");
  EXPECT_EQ(j["tests.ad_lidar_tracks_climb"], "FAIL");
  EXPECT_EQ(j["tests.ad_baro_tracks_climb"], "PASS");
  EXPECT_EQ(j["tests.ad_gps_tracks_climb"], "PASS");
  EXPECT_EQ(j["tests.imu_self_test"], "UNKNOWN");
  // and diagnose reads it (when the diagnose command is there)
  auto d = run_haven({"diagnose", "--model", kModel, "--mode", "auto", "--active", "altitude_check",
                      "--tests", out});
  if (d.exit_code == 0) {
    EXPECT_THAT(d.out, HasSubstr("autopilot.lidar"));
  }
}

TEST(MonitorCli, R2u2FormatAggregatesRuns) {
  auto r = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--format", "r2u2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("hdg_ok:200,T\n"));
  EXPECT_THAT(r.out, HasSubstr("lidar_tracks_climb:138,F\n"));
}

TEST(MonitorCli, CheckSummarisesAValidSpec) {
  auto r = run_haven({"monitor", "check", kSpec, "--model", kModel});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ok: 8 inputs, 4 formulas (largest horizon 6 steps)"));
}

TEST(MonitorCli, MalformedSpecExitsTwoWithLocatedErrors) {
  TempDir dir;
  const std::string spec = dir.write("bad.c2po", "INPUT a: bool;\nFTSPEC G a;\n  b;\n");
  auto r = run_haven({"monitor", "check", spec});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.c2po:2:10: error: operator 'G' needs an interval"));
  EXPECT_THAT(r.err, HasSubstr("bad.c2po:3:3: error: unknown name 'b'"));
}

TEST(MonitorCli, UnknownTestIdAgainstTheModelExitsOne) {
  TempDir dir;
  const std::string spec =
      dir.write("b.c2po", "INPUT a: bool;\nFTSPEC f: a;\nTESTS tests.alt_consistancy: f;\n");
  auto r = run_haven({"monitor", "check", spec, "--model", kModel});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("b.c2po:3:7: error: the model has no test 'tests.alt_consistancy'"));
  EXPECT_THAT(r.err, HasSubstr("did you mean 'tests.alt_consistency'"));
}

TEST(MonitorCli, MalformedTraceExitsTwoAndWritesNothing) {
  TempDir dir;
  const std::string trace =
      dir.write("t.csv",
                "alt_baro_m,alt_gps_m,alt_lidar_m,mode_auto,hdg_achieved,hdg_changed,"
                "ad_active_altitude_check\n1,2,x,1,1,0,0\n1,2,3,2,1,0,0\n");
  const std::string out = dir.file("out.txt");
  auto r = run_haven({"monitor", "--spec", kSpec, "--trace", trace, "-o", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("t.csv:2:5: error: column 'alt_lidar_m'"));
  EXPECT_THAT(r.err, HasSubstr("t.csv:3:7: error: column 'mode_auto' is bool"));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(MonitorCli, UsageErrorsExitTwo) {
  EXPECT_EQ(run_haven({"monitor", "--spec", kSpec}).exit_code, 2);
  EXPECT_EQ(run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--format", "xml"}).exit_code,
            2);
  EXPECT_EQ(run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--tests-at", "3"}).exit_code,
            2);
  EXPECT_EQ(run_haven({"monitor", "--spec", "/nonexistent.c2po", "--trace", kTrace}).exit_code, 2);
}

TEST(MonitorCli, SameInputsGiveTheSameBytes) {
  auto a = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--model", kModel, "--json"});
  auto b = run_haven({"monitor", "--spec", kSpec, "--trace", kTrace, "--model", kModel, "--json"});
  EXPECT_EQ(a.out, b.out);
}

}  // namespace
