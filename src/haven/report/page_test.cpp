#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/report/flight_report.hpp"
#include "haven/report/test_support.hpp"

namespace haven::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

FlightReport sample() {
  FlightReport r;
  r.title = "tiny <flight> & co";
  r.summary = {{"outcome", "diverted"}, {"site", "EAST"}};
  r.world = test::tiny_world();
  r.mode = "auto";
  r.mission = {{"1", 10, 10}, {"2", 90, 10}, {"3", 90, 90}};
  for (int t = 0; t <= 60; ++t) r.track.push_back({double(t), t * 1.5, 10, 14, 4, 0.9});
  r.events = {{20, "fault_injected", "lidar <stuck>"},
              {30, "decision", "divert to EAST"},
              {31, "plan_adopted", "divert"}};
  r.decisions.push_back({30, test::decision_with_routes()});
  return r;
}

TEST(Page, HasEverySectionAndEscapesEveryText) {
  const auto html = render_flight_report(sample());
  for (const char* id : {"summary", "map", "profiles", "trees", "dmatrix", "events"})
    EXPECT_THAT(html, HasSubstr(std::string("<h2 id=\"") + id + "\">"));
  EXPECT_THAT(html, HasSubstr("Flight report: tiny &lt;flight&gt; &amp; co"));
  EXPECT_THAT(html, HasSubstr("lidar &lt;stuck&gt;"));
  EXPECT_THAT(html, Not(HasSubstr("<stuck>")));
  EXPECT_THAT(
      html,
      HasSubstr(
          "<td class=\"rejected\">rejected</td><td>reserved_volume: crosses UAS &lt;2&gt;</td>"));
  EXPECT_THAT(
      html, HasSubstr("Decision 1 at t = 30.0 s: divert (found), schemas [DA] to EAST via EAST-1"));
  EXPECT_THAT(html, HasSubstr("No model."));
}

TEST(Page, IsSelfContainedAndTheSameBytesEveryTime) {
  const auto a = render_flight_report(sample());
  EXPECT_EQ(a, render_flight_report(sample()));
  EXPECT_THAT(a, Not(HasSubstr("http://")));
  EXPECT_THAT(a, Not(HasSubstr("https://")));
  EXPECT_THAT(a, Not(HasSubstr("<script")));
  EXPECT_THAT(a, Not(HasSubstr("<link")));
  EXPECT_THAT(a, Not(HasSubstr("src=")));
  EXPECT_THAT(a, Not(HasSubstr("url(")));
}

TEST(Page, AnEmptyReportStillRenders) {
  const auto html = render_flight_report({});
  EXPECT_THAT(html, HasSubstr("The Decision Maker offered no plan change"));
  EXPECT_THAT(html, HasSubstr("No decision considered a route."));
}

}  // namespace
}  // namespace haven::report
