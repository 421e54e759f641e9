// `haven model …` from the outside: exit codes, messages, files written (and not written).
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
using ::testing::StartsWith;

const std::string kS1000 = source_path("examples/s1000/model.fml.yaml");

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const char* kInvalid =
    "fml: 1\nsystem: s\nmodes: [a]\ncomponents:\n  - id: c\n    faults: [stuck]\n"
    "    tests: [{id: t, causes: [stuk]}]\n";

TEST(ModelCli, CheckAcceptsTheS1000) {
  auto r = run_haven({"model", "check", kS1000});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("valid"));
  EXPECT_EQ(r.err, "");  // no warnings either
}

TEST(ModelCli, CheckVerbosePrintsTheAltitudeAmbiguity) {
  auto r = run_haven({"model", "check", "--verbose", kS1000});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("auto     {autopilot.baro.drift, autopilot.gps.alt_error, "
                               "autopilot.lidar.stuck}: the active tests isolate each fault"));
  EXPECT_THAT(r.out, HasSubstr("modes: ground, auto, manual, land (initial: ground)"));
}

TEST(ModelCli, CheckRejectsAnInvalidModelWithLocatedErrors) {
  TempDir dir;
  const auto file = dir.write("bad.fml.yaml", kInvalid);
  auto r = run_haven({"model", "check", file});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr(file + ":7:30: error: test 'c.t': unknown cause 'stuk' (did you "
                                      "mean 'stuck'?)"));
}

TEST(ModelCli, CheckUnreadableOrUnparseableIsTwo) {
  TempDir dir;
  EXPECT_EQ(run_haven({"model", "check", dir.file("missing.fml.yaml")}).exit_code, 2);
  const auto file = dir.write("syntax.fml.yaml", "fml: 1\nmodes: [a\n");
  auto r = run_haven({"model", "check", file});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("YAML syntax error"));
  EXPECT_EQ(run_haven({"model", "check"}).exit_code, 2);  // no FILE: a usage error
}

TEST(ModelCli, CompileWritesJsonAndOneCsvPerMode) {
  TempDir dir;
  const auto out = dir.file("s1000.json");
  const auto csv_dir = dir.file("dm");
  auto r = run_haven({"model", "compile", kS1000, "-o", out, "--dmatrix-dir", csv_dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read(out));
  EXPECT_EQ(j["format"], "haven-compiled-fml");
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["modes"].size(), 4U);
  for (const char* mode : {"ground", "auto", "manual", "land"}) {
    const std::string csv = read(csv_dir + "/" + mode + ".csv");
    EXPECT_THAT(csv, StartsWith("test,active,power.main_battery.weak,")) << mode;
  }
  // The same model compiles to the same bytes.
  const auto out2 = dir.file("again.json");
  ASSERT_EQ(run_haven({"model", "compile", kS1000, "-o", out2}).exit_code, 0);
  EXPECT_EQ(read(out), read(out2));
  // `check` also validates a compiled document (detected by content), and rejects a corrupt one.
  auto c = run_haven({"model", "check", out});
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_THAT(c.out, HasSubstr("valid compiled model"));
  const auto corrupt = dir.write("corrupt.json", read(out).substr(0, 200));
  EXPECT_EQ(run_haven({"model", "check", corrupt}).exit_code, 2);
}

TEST(ModelCli, CompileLeavesNoFileOnError) {
  TempDir dir;
  const auto bad = dir.write("bad.fml.yaml", kInvalid);
  const auto out = dir.file("out.json");
  auto r = run_haven({"model", "compile", bad, "-o", out, "--dmatrix-dir", dir.file("dm")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(dir.file("dm")));
  // An existing output stays as it was.
  std::ofstream(out) << "previous";
  EXPECT_EQ(run_haven({"model", "compile", bad, "-o", out}).exit_code, 1);
  EXPECT_EQ(read(out), "previous");
  EXPECT_EQ(run_haven({"model", "compile", kS1000}).exit_code, 2);  // -o is required
}

TEST(ModelCli, GraphWritesBothViews) {
  TempDir dir;
  const auto sys = dir.file("system.dot");
  ASSERT_EQ(run_haven({"model", "graph", kS1000, "--view", "system", "-o", sys}).exit_code, 0);
  const std::string dot = read(sys);
  EXPECT_THAT(dot, StartsWith("digraph \"s1000 system\""));
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_autopilot.lidar\""));
  EXPECT_THAT(dot, HasSubstr("\"autopilot.lidar.precise_alt\" -> \"autopilot.nav.precise_alt\" "
                             "[style=bold"));
  const auto fn = dir.file("functions.dot");
  ASSERT_EQ(run_haven({"model", "graph", kS1000, "--view", "functions", "-o", fn}).exit_code, 0);
  EXPECT_THAT(read(fn), HasSubstr("\"power_regulation\" -> \"regulation_a\""));
  EXPECT_THAT(read(fn), HasSubstr("OR (V)"));
  EXPECT_EQ(run_haven({"model", "graph", kS1000, "--view", "tree", "-o", fn}).exit_code, 2);
}

TEST(ModelCli, DmatrixCsvOnStandardOutput) {
  auto r = run_haven({"model", "dmatrix", kS1000, "--mode", "auto", "--format", "csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string header, line;
  std::getline(lines, header);
  std::vector<std::string> columns;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) columns.push_back(c);
  ASSERT_GE(columns.size(), 3U);
  EXPECT_EQ(columns[0], "test");
  EXPECT_EQ(columns[1], "active");
  bool found = false;
  while (std::getline(lines, line)) {
    if (!line.starts_with("tests.alt_consistency,")) continue;
    found = true;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), columns.size());
    EXPECT_EQ(cells[1], "0");
    for (std::size_t i = 2; i < cells.size(); ++i) {
      const bool altimeter = columns[i] == "autopilot.lidar.stuck" ||
                             columns[i] == "autopilot.baro.drift" ||
                             columns[i] == "autopilot.gps.alt_error";
      EXPECT_EQ(cells[i], altimeter ? "1" : "0") << columns[i];
    }
  }
  EXPECT_TRUE(found);
}

TEST(ModelCli, DmatrixUnknownModeIsAUsageError) {
  auto r = run_haven({"model", "dmatrix", kS1000, "--mode", "autoo"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown mode 'autoo'"));
  EXPECT_THAT(r.err, HasSubstr("did you mean 'auto'?"));
  auto t = run_haven({"model", "dmatrix", kS1000, "--mode", "ground"});
  EXPECT_EQ(t.exit_code, 0);
  EXPECT_THAT(t.out, HasSubstr("D-matrix of mode 'ground'"));
}

TEST(ModelCli, SummaryAndHelp) {
  auto s = run_haven({"model", "summary", kS1000});
  EXPECT_EQ(s.exit_code, 0);
  EXPECT_THAT(s.out, HasSubstr("D-matrix per mode"));
  for (const char* sub : {"check", "compile", "graph", "dmatrix", "summary"}) {
    auto h = run_haven({"model", sub, "--help"});
    EXPECT_EQ(h.exit_code, 0) << sub;
    EXPECT_THAT(h.out, HasSubstr("FILE")) << sub;
  }
  auto h = run_haven({"model", "--help"});
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_THAT(h.out, HasSubstr("dmatrix"));
}

}  // namespace
}  // namespace haven::testing
