#include "haven/report/profile.hpp"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/report/test_support.hpp"

namespace haven::report {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// x of every dashed vertical line, in order.
std::vector<double> marker_xs(const std::string& svg) {
  std::vector<double> xs;
  for (const auto& e : test::elements(svg, "line")) {
    if (test::attribute(e.open, "stroke-dasharray").empty()) continue;
    EXPECT_EQ(test::attribute(e.open, "x1"), test::attribute(e.open, "x2"));  // vertical
    xs.push_back(test::number(e.open, "x1"));
  }
  return xs;
}

TEST(Profile, MarksTheFaultTheActiveDiagnosisAndTheContingency) {
  const std::vector<Event> events = {{0, "start", "hover"},
                                     {120, "fault_injected", "lidar stuck"},
                                     {123, "test_failed", "tests.alt"},
                                     {131, "procedure_started", "altitude_check"},
                                     {141, "procedure_ended", "altitude_check"},
                                     {150, "decision", "divert to EAST"},
                                     {150.5, "plan_adopted", "divert"},
                                     {300, "landed", "EAST"}};
  const auto marks = marks_from_events(events);
  std::vector<double> times;
  for (const auto& m : marks) times.push_back(m.t_s);
  EXPECT_THAT(times, ElementsAre(120, 131, 141, 150, 150.5, 300));
  EXPECT_EQ(marks[0].color, "#d00000");
  EXPECT_EQ(marks[1].color, marks[2].color);
  EXPECT_EQ(marks[0].text, "lidar stuck");
}

TEST(Profile, MarksAreDrawnAtTheirTimesOnTheAxis) {
  // 1000 px wide, 40 px margins: t = 0 … 600 s over x = 40 … 960.
  const std::vector<Mark> marks = {{120, "fault", "#d00000", ""}, {450, "landed", "#006000", ""}};
  const std::vector<Series> series = {{"agl", "#111", {{0, 4}, {300, 8}, {600, 0}}}};
  const auto svg = draw_profile(series, marks, "height AGL [m]", 0, 600, 1000, 260);
  const auto xs = marker_xs(svg);
  ASSERT_EQ(xs.size(), 2u);
  EXPECT_NEAR(xs[0], 40 + 120.0 / 600 * 920, 0.01);
  EXPECT_NEAR(xs[1], 40 + 450.0 / 600 * 920, 0.01);
  EXPECT_THAT(svg, HasSubstr(">fault<"));
  EXPECT_THAT(svg, HasSubstr("height AGL [m]"));
}

TEST(Profile, CloseMarksPutTheirLabelsOnSeparateRows) {
  const std::vector<Mark> marks = {
      {100, "a", "#000", ""}, {101, "b", "#000", ""}, {500, "c", "#000", ""}};
  const auto svg = draw_profile({{"s", "#111", {{0, 0}, {600, 1}}}}, marks, "y", 0, 600);
  std::vector<std::pair<std::string, double>> ys;
  for (const auto& e : test::elements(svg, "text"))
    if (test::attribute(e.open, "fill") == "#000" && e.body.size() == 1)
      ys.push_back({e.body, test::number(e.open, "y")});
  ASSERT_EQ(ys.size(), 3u);
  EXPECT_GT(ys[1].second, ys[0].second);         // b below a
  EXPECT_DOUBLE_EQ(ys[2].second, ys[0].second);  // c far away: first row again
}

TEST(Profile, AReportHasThreeChartsWithTheSameMarks) {
  FlightReport r;
  for (int t = 0; t <= 200; ++t)
    r.track.push_back({double(t), double(t), 0, 14, t < 130 ? 4.0 : 8.0, 0.95 - t * 0.001});
  r.events = {{120, "fault_injected", "lidar"}, {130, "procedure_started", "climb"}};
  const auto figures = draw_profiles(r);
  ASSERT_EQ(figures.size(), 3u);
  for (const auto& f : figures) EXPECT_EQ(marker_xs(f.svg).size(), 2u);
  EXPECT_THAT(figures[1].caption, HasSubstr("height above ground"));
}

}  // namespace
}  // namespace haven::report
