#include "haven/report/svg.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(Svg, EscapesMarkupInTextAndTitles) {
  EXPECT_EQ(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
  SvgFigure fig(200, 100, true);
  Style s;
  s.title = "rejected: crosses <volume> of UAS-2";
  fig.polyline({{0, 0}, {10, 10}}, s);
  const auto svg = fig.render();
  EXPECT_THAT(svg, HasSubstr("&lt;volume&gt;"));
  EXPECT_THAT(svg, Not(HasSubstr("<volume>")));
}

// North is up: a point further north is drawn higher (smaller SVG y).
TEST(Svg, MapKeepsNorthUpAndMetresSquare) {
  SvgFigure fig(400, 400, true);
  Bounds b;
  b.include({0, 0});
  b.include({100, 100});
  fig.set_bounds(b);
  fig.circle({50, 90}, 3, {});
  fig.circle({50, 10}, 3, {});
  const auto svg = fig.render();
  const auto first = svg.find("cy=\""), second = svg.find("cy=\"", first + 1);
  const double y_north = std::stod(svg.substr(first + 4)),
               y_south = std::stod(svg.substr(second + 4));
  EXPECT_LT(y_north, y_south);
  // 80 m of northing over a 320 px plot of 100 m: 256 px apart.
  EXPECT_NEAR(y_south - y_north, 256, 0.01);
}

TEST(Svg, SameFigureSameBytes) {
  const auto draw = [] {
    SvgFigure fig(300, 200, false);
    fig.polyline({{0, 1}, {1, 2.5}, {2, 0.25}}, {});
    fig.vertical_marker(1, "fault", "#c00");
    fig.axes("t [s]", "alt [m]");
    return fig.render();
  };
  EXPECT_EQ(draw(), draw());
  EXPECT_THAT(draw(), HasSubstr("fault"));
}

TEST(Svg, NonFiniteCoordinatesAreSkippedNotPrinted) {
  SvgFigure fig(100, 100, true);
  fig.polyline({{0, 0}, {std::nan(""), 1}, {2, 2}}, {});
  EXPECT_THAT(fig.render(), Not(HasSubstr("nan")));
}

}  // namespace
}  // namespace haven::report
