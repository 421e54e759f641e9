#include "haven/core/json.hpp"

#include <gtest/gtest.h>

namespace haven::core {
namespace {

TEST(Json, ParsesADocument) {
  auto j = parse_json_document(R"({"a": [1, 2.5]})", "x.json");
  ASSERT_TRUE(j);
  EXPECT_EQ((*j)["a"][1].get<double>(), 2.5);
}

TEST(Json, SyntaxErrorIsLocatedAtLineAndColumn) {
  auto j = parse_json_document("{\n  \"a\": 1,\n  \"b\" 2\n}", "x.json");
  ASSERT_FALSE(j);
  EXPECT_EQ(j.error().kind, ErrorKind::parse);
  ASSERT_EQ(j.error().details.items().size(), 1u);
  const auto& where = j.error().details.items()[0].location;
  EXPECT_EQ(where.file, "x.json");
  EXPECT_EQ(where.line, 3u);
  EXPECT_EQ(where.column, 7u);
}

// nlohmann throws out_of_range (not parse_error) for a number beyond a double; found by fuzz_fml.
TEST(Json, NumberTooLargeIsAParseErrorNotAnException) {
  auto j = parse_json_document(R"({"lon": -122.0612e787})", "x.json");
  ASSERT_FALSE(j);
  EXPECT_EQ(j.error().kind, ErrorKind::parse);
  EXPECT_NE(j.error().details.format_all().find("number overflow"), std::string::npos);
}

TEST(Json, OffsetToLineAndColumn) {
  const auto loc = location_of_offset("ab\ncd", "f", 4);
  EXPECT_EQ(loc.line, 2u);
  EXPECT_EQ(loc.column, 2u);
}

TEST(Json, AKeyGivenTwiceIsRefusedAtItsSecondPlace) {
  auto j = parse_json_document("{\"a\": 1,\n \"b\": {\"c\": 2, \"c\": 3},\n \"a\": 4}", "x.json");
  ASSERT_FALSE(j);
  EXPECT_EQ(j.error().kind, ErrorKind::parse);
  EXPECT_EQ(j.error().details.format_all(),
            "x.json:3:2: error: key \"a\" is given twice (first at line 1, column 2)\n"
            "x.json:2:16: error: key \"c\" is given twice (first at line 2, column 8)\n");
  // Equal keys in different objects are not duplicates.
  EXPECT_TRUE(parse_json_document(R"([{"a": 1}, {"a": 2, "b": {"a": 3}}])", "x.json"));
}

}  // namespace
}  // namespace haven::core
