#include "haven/diagnosis/results.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/diagnosis/test_model.hpp"

namespace haven::diagnosis {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;

TEST(Results, JsonObjectOfResultWords) {
  const auto r = parse_results(R"({"T1": "PASS",
  "T2":"FAIL", "T3" : "UNKNOWN"})",
                               "r.json");
  ASSERT_TRUE(r.has_value()) << r.error().details.format_all();
  ASSERT_THAT(*r, SizeIs(3));
  EXPECT_EQ((*r)[1].test_id, "T2");
  EXPECT_EQ((*r)[1].result, TestResult::fail);
  EXPECT_EQ((*r)[1].where.line, 2u);
  EXPECT_EQ((*r)[1].where.column, 3u);
  EXPECT_FALSE((*r)[1].t_s.has_value());
}

TEST(Results, JsonResultObjectsCarryTheirTime) {
  const auto r = parse_results(R"({"a\u00e9\n": {"t_s": 1.5e1, "result": "FAIL"}})", "r.json");
  ASSERT_TRUE(r.has_value()) << r.error().details.format_all();
  EXPECT_EQ((*r)[0].test_id, "a\xc3\xa9\n");
  EXPECT_EQ((*r)[0].t_s, 15.0);
}

TEST(Results, EmptyObjectAndEmptyFileGiveNoResults) {
  EXPECT_THAT(parse_results(" {} ", "r.json").value(), SizeIs(0));
  EXPECT_THAT(parse_results("", "r.csv").value(), SizeIs(0));
}

TEST(Results, JsonSyntaxErrorIsLocated) {
  const auto r = parse_results("{\"T1\": \"PASS\"\n \"T2\": \"FAIL\"}", "r.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, core::ErrorKind::parse);
  ASSERT_EQ(r.error().details.items().size(), 1u);
  const auto& d = r.error().details.items()[0];
  EXPECT_EQ(d.location.file, "r.json");
  EXPECT_EQ(d.location.line, 2u);
  EXPECT_EQ(d.location.column, 2u);
  EXPECT_THAT(d.message, HasSubstr("',' or '}'"));
}

TEST(Results, EveryBadWordAndDuplicateIsReportedAtOnce) {
  const auto r =
      parse_results(R"({"T1": "pass", "T2": "FAIL", "T2": "PASS", "T3": "FAL"})", "r.json");
  ASSERT_FALSE(r.has_value());
  const auto& items = r.error().details.items();
  ASSERT_EQ(items.size(), 3u);
  EXPECT_EQ(items[0].location.column, 8u);
  EXPECT_THAT(items[0].hint, HasSubstr("PASS"));
  EXPECT_THAT(items[1].message, HasSubstr("twice"));
  EXPECT_THAT(items[2].hint, HasSubstr("FAIL"));
}

TEST(Results, JsonRejectsWhatIsNotAFlatObject) {
  for (const char* bad :
       {"[1]", "{\"T1\": 1}", "{\"T1\": \"PASS\",}", "{\"T1\": \"PASS\"} x",
        "{\"T1\": {\"result\": \"PASS\", \"when\": 1}}", "{\"T1\": {\"t_s\": 1}}",
        "{\"T1\": {\"result\": \"PASS\", \"t_s\": 1e999}}", "{\"T1\": \"PA\\qSS\"}",
        "{\"\\ud800\": \"PASS\"}", "{\"T1\": \"PASS\""}) {
    const auto r = parse_results(bad, "r.json");
    EXPECT_FALSE(r.has_value()) << bad;
    if (!r) {
      EXPECT_GE(r.error().details.items().size(), 1u) << bad;
      for (const auto& d : r.error().details.items()) EXPECT_GE(d.location.line, 1u) << bad;
    }
  }
}

TEST(Results, JsonSemanticProblemsAreAllReportedAtTheirPlace) {
  const auto r = parse_results(
      "{\"T1\": {\"result\": \"PASS\", \"result\": \"FAIL\"},\n"
      " \"T2\": {\"result\": \"PASS\", \"t_s\": \"soon\"},\n"
      " \"T3\": [\"PASS\"], \"T4\": {\"reslt\": \"PASS\"}}",
      "r.json");
  ASSERT_FALSE(r.has_value());
  const auto& items = r.error().details.items();
  ASSERT_EQ(items.size(), 5u) << r.error().details.format_all();
  EXPECT_EQ(items[0].location.line, 1u);
  EXPECT_EQ(items[0].location.column, 27u);
  EXPECT_THAT(items[0].message, HasSubstr("\"result\" is given twice"));
  EXPECT_EQ(items[1].location.line, 2u);
  EXPECT_THAT(items[1].message, HasSubstr("seconds for \"t_s\", found a string"));
  EXPECT_EQ(items[2].location.line, 3u);
  EXPECT_EQ(items[2].location.column, 8u);
  EXPECT_THAT(items[2].message, HasSubstr("found an array"));
  EXPECT_THAT(items[3].message, HasSubstr("unknown key 'reslt'"));
  EXPECT_THAT(items[3].hint, HasSubstr("result"));
  EXPECT_THAT(items[4].message, HasSubstr("no \"result\""));
}

TEST(Results, JsonThatIsNotAnObjectSaysWhatItIs) {
  const auto r = parse_results("  {} ", "r.json");
  ASSERT_TRUE(r.has_value());
  // '{' tells JSON; anything else is read as CSV (and a JSON array is not a test id).
  const auto bad = parse_results("{\"T1\": true}", "r.json");
  ASSERT_FALSE(bad.has_value());
  EXPECT_THAT(bad.error().details.items()[0].message, HasSubstr("found a boolean"));
}

TEST(Results, CsvWithHeaderCommentsAndTimes) {
  const auto r = parse_results(
      "# from the monitor\r\ntest,result,t_s\r\n T1 , FAIL, 3.25\r\n\r\nT2,PASS\n", "r.csv");
  ASSERT_TRUE(r.has_value()) << r.error().details.format_all();
  ASSERT_THAT(*r, SizeIs(2));
  EXPECT_EQ((*r)[0].test_id, "T1");
  EXPECT_EQ((*r)[0].where.line, 3u);
  EXPECT_EQ((*r)[0].where.column, 2u);
  EXPECT_EQ((*r)[0].t_s, 3.25);
  EXPECT_EQ((*r)[1].result, TestResult::pass);
}

TEST(Results, CsvProblemsAreAllReportedWithLineAndColumn) {
  const auto r = parse_results("T1,FAIL\nT2\nT3,MAYBE\nT4,PASS,soon\nT1,PASS\n", "r.csv");
  ASSERT_FALSE(r.has_value());
  const auto& items = r.error().details.items();
  ASSERT_EQ(items.size(), 4u);
  EXPECT_THAT(r.error().message, HasSubstr("4 problems"));
  EXPECT_EQ(items[0].location.line, 2u);
  EXPECT_EQ(items[1].location.line, 3u);
  EXPECT_EQ(items[1].location.column, 4u);
  EXPECT_EQ(items[2].location.line, 4u);
  EXPECT_EQ(items[2].location.column, 9u);
  EXPECT_EQ(items[3].location.line, 5u);
  EXPECT_THAT(items[3].message, HasSubstr("twice"));
}

TEST(Results, UnknownTestIdsAreUsageErrorsWithASuggestion) {
  const auto model = testing::model_from_rows({"11"});
  auto entries = parse_results("T1,FAIL\nT3,PASS\nX9,PASS\n", "r.csv").value();
  const auto r = resolve_results(entries, model);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, core::ErrorKind::usage);
  ASSERT_EQ(r.error().details.items().size(), 2u);
  EXPECT_EQ(r.error().details.items()[0].location.line, 2u);
  EXPECT_THAT(r.error().details.items()[0].hint, HasSubstr("T1"));
  entries.resize(1);
  const auto ok = resolve_results(entries, model);
  ASSERT_TRUE(ok.has_value());
  ASSERT_THAT(*ok, SizeIs(2));
  EXPECT_EQ((*ok)[0].result, TestResult::fail);
  EXPECT_EQ((*ok)[1].result, TestResult::unknown);
}

RC_GTEST_PROP(ResultsProperty, WrittenJsonAndCsvReadBack, ()) {
  const int n = *rc::gen::inRange(0, 20);
  std::string json = "{", csv = "test,result\n";
  std::vector<std::pair<std::string, TestResult>> want;
  for (int i = 0; i < n; ++i) {
    const std::string id = "t." + std::to_string(i);
    const TestResult r = *rc::gen::element(TestResult::pass, TestResult::fail, TestResult::unknown);
    want.emplace_back(id, r);
    json += (i ? ", \"" : "\"") + id + "\": \"" + std::string(to_string(r)) + "\"";
    csv += id + "," + std::string(to_string(r)) + "\n";
  }
  json += "}";
  for (const std::string& text : {json, csv}) {
    const auto got = parse_results(text, "x");
    RC_ASSERT(got.has_value());
    RC_ASSERT(got->size() == want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      RC_ASSERT((*got)[i].test_id == want[i].first);
      RC_ASSERT((*got)[i].result == want[i].second);
    }
  }
}

RC_GTEST_PROP(ResultsProperty, ArbitraryBytesNeverCrashAndErrorsAreLocated, ()) {
  const std::string text = *rc::gen::container<std::string>(rc::gen::element(
      '{', '}', '"', ':', ',', '\\', 'u', 'P', 'A', 'S', 'F', 'I', 'L', '\n', ' ', '1', '.', 'e'));
  const auto r = parse_results(text, "x");
  if (!r) {
    RC_ASSERT(!r.error().details.empty());
    for (const auto& d : r.error().details.items()) RC_ASSERT(d.location.line >= 1u);
  }
}

}  // namespace
}  // namespace haven::diagnosis
