#include "haven/report/html.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(HtmlPage, IsSelfContainedAndEscapesText) {
  HtmlPage page("S1000 <case study>");
  page.heading("Events");
  page.table({"t [s]", "event"}, {{"120", "LIDAR stuck"}, {"134", "altitude check <climb 4 m>"}});
  page.figure("<svg></svg>", "map");
  const auto html = page.render();
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("&lt;climb 4 m&gt;"));
  EXPECT_THAT(html, HasSubstr("<svg></svg>"));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("http://www.w3.org/1999")));  // nothing fetched
  EXPECT_THAT(html, Not(HasSubstr("src=")));
}

}  // namespace
}  // namespace haven::report
