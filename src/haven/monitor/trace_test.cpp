// Trace CSV reading: both dialects, cell kinds, located errors.
#include "haven/monitor/trace.hpp"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::monitor {
namespace {

TEST(TraceCsv, ReadsAPlainHeaderAndEveryKindOfCell) {
  auto t = parse_trace_csv("t_s,alt_m,ok\n0,1.5,true\n1,,false\n2,nan,1\n", "a.csv");
  ASSERT_TRUE(t.has_value()) << t.error().details.format_all();
  ASSERT_EQ(t->columns.size(), 3u);
  ASSERT_EQ(t->rows.size(), 3u);
  EXPECT_EQ(t->rows[0].cells[1].status, Status::ok);
  EXPECT_DOUBLE_EQ(t->rows[0].cells[1].value, 1.5);
  EXPECT_EQ(t->rows[0].cells[2].value, 1);
  EXPECT_EQ(t->rows[1].cells[1].status, Status::stale);  // empty: nothing arrived
  EXPECT_EQ(t->rows[2].cells[1].status, Status::error);  // nan
  EXPECT_DOUBLE_EQ(t->rows[2].t_s, 2.0);
  EXPECT_EQ(t->step_count(), 3);
}

TEST(TraceCsv, ReadsR2u2HeaderAndEventRows) {
  auto t = parse_trace_csv("# a,b\n1,0\n@5 0,1\n1,1\n", "r.csv");
  ASSERT_TRUE(t.has_value()) << t.error().details.format_all();
  ASSERT_EQ(t->rows.size(), 3u);
  EXPECT_EQ(t->rows[0].step, 0);
  EXPECT_EQ(t->rows[1].step, 5);
  EXPECT_EQ(t->rows[2].step, 6);
  EXPECT_EQ(t->step_count(), 7);
  EXPECT_EQ(t->columns[0], "a");
}

TEST(TraceCsv, ChecksDeclaredTypesAndColumns) {
  const std::map<std::string, SignalType> types = {
      {"flag", SignalType::boolean}, {"n", SignalType::integer}, {"gone", SignalType::real}};
  auto t = parse_trace_csv("flag,n\n2,1.5\n", "typed.csv", &types);
  ASSERT_FALSE(t.has_value());
  const auto& d = t.error().details.items();
  ASSERT_EQ(d.size(), 3u) << t.error().details.format_all();
  EXPECT_NE(d[0].message.find("no column 'gone'"), std::string::npos);
  EXPECT_EQ(d[1].location.line, 2u);
  EXPECT_EQ(d[1].location.column, 1u);
  EXPECT_NE(d[1].message.find("bool"), std::string::npos);
  EXPECT_EQ(d[2].location.column, 3u);
  EXPECT_NE(d[2].message.find("int"), std::string::npos);
}

struct BadTrace {
  const char* name;
  const char* text;
  std::uint32_t line, column;
  const char* message;
};

const BadTrace kBad[] = {
    {"empty", "", 1, 1, "empty"},
    {"bad header name", "a,2b\n", 1, 3, "signal name"},
    {"duplicate column", "a,a\n", 1, 3, "twice"},
    {"too few cells", "a,b\n1\n", 2, 1, "expected 2 cells"},
    {"not a number", "a\n1.2.3\n", 2, 1, "expected a number"},
    {"event step goes back", "# a\n@3 1\n@2 0\n", 3, 1, "does not come after"},
    {"bad event stamp", "# a\n@x 1\n", 2, 1, "step number"},
    {"event step too large", "# a\n@999999999999 1\n", 2, 1, "beyond the largest step"},
    {"time does not increase", "t_s,a\n1,0\n1,1\n", 3, 1, "does not increase"},
    {"time missing", "t_s,a\n0,1\n,1\n", 3, 1, "time stamp"},
};

class MalformedTrace : public ::testing::TestWithParam<BadTrace> {};
TEST_P(MalformedTrace, IsRefusedWithALocatedError) {
  const BadTrace& b = GetParam();
  auto t = parse_trace_csv(b.text, "bad.csv");
  ASSERT_FALSE(t.has_value()) << b.name;
  EXPECT_EQ(t.error().kind, core::ErrorKind::parse);
  const auto& d = t.error().details.items().front();
  EXPECT_EQ(d.location.line, b.line) << core::format(d);
  EXPECT_EQ(d.location.column, b.column) << core::format(d);
  EXPECT_NE(d.message.find(b.message), std::string::npos) << core::format(d);
}
INSTANTIATE_TEST_SUITE_P(Traces, MalformedTrace, ::testing::ValuesIn(kBad), [](const auto& info) {
  std::string n = info.param.name;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
});

// Whatever is written as numbers comes back as the same numbers.
RC_GTEST_PROP(TraceCsv, RoundTripsRandomTables, ()) {
  const int cols = *rc::gen::inRange(1, 5);
  const int rows = *rc::gen::inRange(0, 20);
  std::string text;
  for (int c = 0; c < cols; ++c) text += (c ? ",s" : "s") + std::to_string(c);
  text += "\n";
  std::vector<std::vector<int>> values;
  for (int r = 0; r < rows; ++r) {
    std::vector<int> row;
    for (int c = 0; c < cols; ++c) {
      const int v = *rc::gen::inRange(-1000, 1000);
      row.push_back(v);
      text += (c ? "," : "") + std::to_string(v);
    }
    values.push_back(row);
    text += "\n";
  }
  auto t = parse_trace_csv(text, "rt.csv");
  RC_ASSERT(t.has_value());
  RC_ASSERT(t->rows.size() == values.size());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) RC_ASSERT(t->rows[r].cells[c].value == values[r][c]);
}

}  // namespace
}  // namespace haven::monitor
