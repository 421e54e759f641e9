#include "haven/report/map.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/report/test_support.hpp"

namespace haven::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using test::count;

// The extent in pixels of the first element `tag` whose attributes contain `marker`.
struct Extent {
  double width = 0, height = 0;
  std::size_t points = 0;
};
Extent extent_of(const std::string& svg, const std::string& tag, const std::string& marker) {
  for (const auto& e : test::elements(svg, tag)) {
    if (e.open.find(marker) == std::string::npos) continue;
    const auto pts = test::parse_points(test::attribute(e.open, "points"));
    if (pts.empty()) return {};
    double x0 = pts[0].x, x1 = x0, y0 = pts[0].y, y1 = y0;
    for (const auto& p : pts) {
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y);
      y1 = std::max(y1, p.y);
    }
    return {x1 - x0, y1 - y0, pts.size()};
  }
  return {};
}

TEST(Map, DrawsEveryVolumeFenceAndSiteOfTheWorldWithLabels) {
  FlightReport r;
  r.world = test::tiny_world();
  const auto svg = draw_map(r);
  // Two volumes, one keep-out fence (tint + outline), one no-fly: four volumes/fence polygons.
  EXPECT_EQ(count(svg, "<polygon "), r.world->volumes().size() + 2 * r.world->fences().size());
  EXPECT_THAT(svg, HasSubstr("H EAST"));
  EXPECT_THAT(svg, HasSubstr("H SOUTH (closed)"));
  EXPECT_THAT(svg, HasSubstr(">own<"));
  EXPECT_THAT(svg, HasSubstr("UAS &lt;2&gt;"));  // the name, escaped
  EXPECT_THAT(svg, Not(HasSubstr("UAS <2>")));
  EXPECT_THAT(svg, HasSubstr("fence south-fence"));
  EXPECT_THAT(svg, HasSubstr("may be crossed with precision_altitude"));
  // Metres stay square: the own volume is 100 × 100 m, the other's 200 × 100 m.
  const auto own = extent_of(svg, "polygon", "stroke=\"#2f6fd0\"");
  const auto other = extent_of(svg, "polygon", "stroke=\"#e6b800\"");
  ASSERT_GT(own.width, 10);
  EXPECT_NEAR(own.width, own.height, 0.05);
  EXPECT_NEAR(other.width, 2 * other.height, 0.05);
  EXPECT_NEAR(other.height, own.height, 0.05);
  EXPECT_EQ(own.points, 5u);  // closed ring of a square
}

TEST(Map, RejectedRoutesAreRedWithTheirReasonAndTheChosenOneGreenOnTop) {
  FlightReport r;
  r.world = test::tiny_world();
  r.decisions.push_back({130, test::decision_with_routes()});
  const auto svg = draw_map(r);
  std::vector<std::string> red, green;
  std::size_t last_red = 0, first_green = 0, index = 0;
  for (const auto& e : test::elements(svg, "polyline")) {
    ++index;
    const auto stroke = test::attribute(e.open, "stroke");
    if (stroke == "#d00000") {
      red.push_back(test::title_of(e));
      last_red = index;
    }
    if (stroke == "#00a000") {
      green.push_back(test::title_of(e));
      if (!first_green) first_green = index;
    }
  }
  // The reason is the red route's tooltip, escaped.
  ASSERT_EQ(red.size(), 1u);
  EXPECT_THAT(red[0], HasSubstr("reserved_volume: crosses UAS &lt;2&gt;"));
  EXPECT_THAT(red[0], HasSubstr("to NW via NW-direct"));
  ASSERT_EQ(green.size(), 1u);
  EXPECT_THAT(green[0], HasSubstr("to EAST via EAST-1 — chosen"));
  // The chosen route comes after the rejected one (drawn on top).
  EXPECT_GT(first_green, last_red);
  // The rejection is marked where it happened: (250, 50) on the red route.
  bool marked = false;
  for (const auto& c : test::elements(svg, "circle"))
    if (test::attribute(c.open, "fill") == "#d00000")
      marked = test::title_of(c).find("(at 250.0 E, 50.0 N, t = 150.0 s)") != std::string::npos;
  EXPECT_TRUE(marked);
  // And the table of routes carries the same reason.
  const auto routes = considered_routes(r.decisions);
  ASSERT_EQ(routes.size(), 2u);
  EXPECT_EQ(routes[0].reason, "reserved_volume: crosses UAS <2>");
  EXPECT_EQ(routes[1].verdict, planning::Verdict::chosen);
  EXPECT_TRUE(routes[1].reason.empty());
}

TEST(Map, WithoutAWorldTheTracksAreStillDrawn) {
  FlightReport r;
  r.track = {{0, 0, 0, 10, 4, 0.9}, {1, 10, 5, 10, 4, 0.89}};
  r.mission = {{"1", 0, 0}, {"2", 50, 0}};
  const auto svg = draw_map(r);
  EXPECT_EQ(count(svg, "<polyline "), 2u);
  EXPECT_THAT(svg, HasSubstr("planned track"));
  EXPECT_THAT(svg, HasSubstr("flown track"));
}

}  // namespace
}  // namespace haven::report
