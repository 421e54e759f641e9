#include "haven/report/dmatrix.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::report {
namespace {

using ::testing::HasSubstr;

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Two modes; in "auto" test 0 detects faults 0 and 2, test 1 (active) fault 1; in "manual"
// test 1 is not observable.
fml::CompiledModel tiny_model() {
  fml::CompiledModel m;
  m.system = "s<1>";
  m.modes = {"auto", "manual"};
  m.faults = {{"lidar.stuck", 0, {}}, {"baro.drift", 0, {}}, {"gps.alt_error", 0, {}}};
  m.tests = {{"tests.alt", 0, false, false}, {"tests.climb", 0, true, false}};
  for (const auto& mode : m.modes) {
    fml::ModeMatrix mm;
    mm.mode = mode;
    mm.observable = {true, mode == "auto"};
    mm.cover = {core::Bitset(3), core::Bitset(3)};
    mm.cover[0].set(0);
    mm.cover[0].set(2);
    if (mode == "auto") mm.cover[1].set(1);
    m.matrices.push_back(mm);
  }
  return m;
}

TEST(DMatrix, OneFilledCellPerDetectedFault) {
  const auto t = dmatrix_table(tiny_model(), "auto", 100, 100);
  EXPECT_EQ(t.mode, "auto");
  EXPECT_EQ(count(t.html, "<td class=\"x\">1</td>"), 3u);
  EXPECT_EQ(count(t.html, "<th class=\"f\">"), 3u);
  EXPECT_THAT(t.html, HasSubstr("tests.climb (AD)"));
  EXPECT_THAT(t.html, HasSubstr("<th class=\"f\">gps.alt_error</th>"));
  // Row of tests.alt: x, empty, x.
  EXPECT_THAT(
      t.html,
      HasSubstr("tests.alt</td><td class=\"x\">1</td><td></td><td class=\"x\">1</td><td>2</td>"));
}

TEST(DMatrix, TheRunsModeIsShownAndUnobservableTestsGreyed) {
  const auto t = dmatrix_table(tiny_model(), "manual", 100, 100);
  EXPECT_EQ(t.mode, "manual");
  EXPECT_EQ(count(t.html, "<td class=\"x\">1</td>"), 2u);
  EXPECT_THAT(t.html,
              HasSubstr("<tr class=\"off\"><td class=\"t\">tests.climb (AD) (not in this mode)"));
}

TEST(DMatrix, AnUnknownModeFallsBackToTheInitialOne) {
  const auto t = dmatrix_table(tiny_model(), "nonsense", 100, 100);
  EXPECT_EQ(t.mode, "auto");
}

TEST(DMatrix, CapsCountWhatIsLeftOut) {
  const auto t = dmatrix_table(tiny_model(), "auto", 1, 2);
  EXPECT_EQ(t.tests_left_out, 1u);
  EXPECT_EQ(t.faults_left_out, 1u);
  EXPECT_EQ(count(t.html, "<th class=\"f\">"), 2u);
  // The detects column still counts every fault of the row.
  EXPECT_THAT(t.html, HasSubstr("<td>2</td></tr>"));
}

}  // namespace
}  // namespace haven::report
