#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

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

// --- haven simulate --report (docs/formats/report.md) -----------------------------------------

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The case study's report, flown once for the tests below (the flight takes a while under ASan).
const std::string& case_study_report() {
  static const std::string html = [] {
    TempDir dir;
    const auto out = dir.file("s1000.html");
    auto r = run_haven({"simulate", source_path("examples/s1000/scenario.yaml"), "--report", out});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_file(out);
  }();
  return html;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(SimulateReport, CaseStudyReportHasTheMapProfilesTreeAndDMatrix) {
  const auto& html = case_study_report();
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_THAT(html, HasSubstr("</html>\n"));
  for (const char* id : {"summary", "map", "profiles", "trees", "dmatrix", "events"})
    EXPECT_THAT(html, HasSubstr(std::string("<h2 id=\"") + id + "\">")) << id;
  // The map: the three pads labelled, the own and the others' volumes, the chosen route to EAST.
  EXPECT_THAT(html, HasSubstr("H EAST"));
  EXPECT_GE(count(html, ">H "), 3u);
  EXPECT_THAT(html, HasSubstr("own_operating"));
  EXPECT_THAT(html, HasSubstr("reserved_other"));
  EXPECT_THAT(html, HasSubstr("stroke=\"#00a000\" fill=\"none\" stroke-width=\"3.20\""));
  // At least one route drawn red with its reason as its tooltip, the same reason in the table.
  std::string check;
  for (auto at = html.find("<polyline "); at != std::string::npos && check.empty();
       at = html.find("<polyline ", at + 1)) {
    const auto end = html.find("</polyline>", at);
    const auto element = html.substr(at, end - at);
    if (element.find("stroke=\"#d00000\"") == std::string::npos) continue;
    for (const std::string verdict : {"— rejected: ", "— not_applicable: "}) {
      const auto r = element.find(verdict);
      if (r == std::string::npos) continue;
      const auto from = r + verdict.size();
      check = element.substr(from, element.find(':', from) - from);
    }
  }
  ASSERT_FALSE(check.empty()) << "no red route with a reason";
  EXPECT_THAT(html, HasSubstr("rejected</td><td>" + check + ": "));
  // The profiles mark the fault at 120 s and the active diagnosis.
  EXPECT_THAT(html, HasSubstr(">fault</text>"));
  EXPECT_THAT(html, HasSubstr(">AD start</text>"));
  EXPECT_THAT(html, HasSubstr("<td>120.0</td><td>fault</td>"));
  // A search tree per decision, the D-matrix with the altitude faults, the event table.
  EXPECT_THAT(html, HasSubstr("Decision 1 at t = "));
  EXPECT_THAT(html, HasSubstr("<th class=\"f\">autopilot.lidar.stuck</th>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"x\">1</td>"));
  EXPECT_THAT(html, HasSubstr("<td>fault_injected</td>"));
  EXPECT_THAT(html, HasSubstr("<td>landed</td>"));
}

TEST(SimulateReport, CaseStudyReportIsSelfContained) {
  const auto& html = case_study_report();
  ASSERT_FALSE(html.empty());
  EXPECT_THAT(html, Not(HasSubstr("http://")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  EXPECT_THAT(html, Not(HasSubstr("<img")));
  EXPECT_THAT(html, Not(HasSubstr("src=")));
  EXPECT_THAT(html, Not(HasSubstr("url(")));
  EXPECT_THAT(html, Not(HasSubstr("@import")));
  // Every link is to an anchor of the page itself.
  for (auto at = html.find("href=\""); at != std::string::npos; at = html.find("href=\"", at + 1))
    EXPECT_EQ(html[at + 6], '#') << html.substr(at, 40);
}

TEST(SimulateReport, SameScenarioAndSeedGiveTheSameReportBytes) {
  const auto& first = case_study_report();
  ASSERT_FALSE(first.empty());
  TempDir dir;
  const auto out = dir.file("again.html");
  auto r = run_haven({"simulate", source_path("examples/s1000/scenario.yaml"), "--report", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(read_file(out) == first);  // not EXPECT_EQ: the page is large
}

// A short flight (the report is written after it): a path whose folder does not exist, or that
// is a folder, is an output error — exit 2, a message, and no file (nor a temporary) left.
TEST(SimulateReport, AnUnwritableReportPathIsExit2AndLeavesNoFile) {
  TempDir dir;
  const std::string s1000 = source_path("examples/s1000");
  const auto scenario = dir.write(
      "short.yaml", "scenario: 1\nmodel: " + s1000 + "/model.fml.yaml\nmonitors: " + s1000 +
                        "/monitors.c2po\nworld: [" + s1000 + "/world/field.geojson, " + s1000 +
                        "/mission.plan]\naircraft: " + s1000 +
                        "/aircraft.yaml\nsim: {duration_s: 3}\n");
  const auto missing = dir.file("no-such-folder/report.html");
  auto r = run_haven({"simulate", scenario, "--report", missing});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no-such-folder"));
  EXPECT_FALSE(std::filesystem::exists(missing));

  const auto folder = dir.file("taken");
  std::filesystem::create_directory(folder);
  r = run_haven({"simulate", scenario, "--report", folder});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(std::filesystem::is_directory(folder));
  EXPECT_TRUE(std::filesystem::is_empty(folder));
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"short.yaml", "taken"}));
}

}  // namespace
}  // namespace haven::testing
