#include "haven/core/located_json.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::core {
namespace {

using ::testing::HasSubstr;

TEST(LocatedJson, MalformedInputIsLocated) {
  auto r = parse_located_json("{\n  \"a\": [1, 2,,]\n}", "x.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().details.format_all(),
            "x.json:2:14: error: unexpected character ',', expected a value\n");
  EXPECT_FALSE(parse_located_json(std::string(1000, '['), "deep.json").has_value());
  EXPECT_FALSE(parse_located_json("1e999", "big.json").has_value());
  auto s = parse_located_json(R"("\u00e9\ud83d\ude00")", "s.json");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->string, "\xC3\xA9\xF0\x9F\x98\x80");
}

TEST(LocatedJson, KeysAndValuesKeepTheirPlaceInCharacters) {
  // "é" is two bytes and one column.
  auto r = parse_located_json("{\"é\": 1,\n  \"b\":  [true]}", "x.json");
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->keys.size(), 2u);
  EXPECT_EQ(r->key_positions[0].line, 1u);
  EXPECT_EQ(r->key_positions[0].column, 2u);
  EXPECT_EQ(r->values[0].column, 7u);
  EXPECT_EQ(r->key_positions[1].line, 2u);
  EXPECT_EQ(r->key_positions[1].column, 3u);
  EXPECT_EQ(r->values[1].column, 9u);
  EXPECT_EQ(r->values[1].items[0].column, 10u);
}

TEST(LocatedJson, DuplicateKeysAreKeptAndTheReaderRefusesThem) {
  auto r = parse_located_json("{\"a\": 1, \"b\": 2,\n \"a\": 3}", "x.json");
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->keys.size(), 3u);
  EXPECT_EQ(r->find("a")->number, 1.0);  // the first
  Diagnostics diags;
  JsonReader reader("x.json", diags);
  EXPECT_EQ(reader.number(*r, "b", true), 2.0);
  EXPECT_FALSE(diags.has_errors());
  EXPECT_EQ(reader.number(*r, "a", true), 1.0);
  ASSERT_EQ(diags.error_count(), 1u);
  EXPECT_EQ(diags.format_all(),
            "x.json:2:2: error: key \"a\" is given twice (first at line 1, column 2)\n");
}

TEST(LocatedJson, ReaderReportsMissingKeysAndWrongTypesAtTheirPlace) {
  auto r = parse_located_json("{\"n\": \"five\", \"o\": []}", "x.json");
  ASSERT_TRUE(r.has_value());
  Diagnostics diags;
  JsonReader reader("x.json", diags);
  EXPECT_FALSE(reader.number(*r, "n", true).has_value());
  EXPECT_EQ(reader.object(*r, "o", true), nullptr);
  EXPECT_EQ(reader.member(*r, "missing", true), nullptr);
  EXPECT_EQ(reader.member(*r, "optional", false), nullptr);
  ASSERT_EQ(diags.error_count(), 3u);
  const std::string all = diags.format_all();
  EXPECT_THAT(all, HasSubstr("x.json:1:7: error: \"n\" must be a number, got a string"));
  EXPECT_THAT(all, HasSubstr("x.json:1:20: error: \"o\" must be an object, got an array"));
  EXPECT_THAT(all, HasSubstr("x.json:1:1: error: missing required key \"missing\""));
}

TEST(LocatedJson, StringListsKeepTheStringsAndLocateTheRest) {
  auto r = parse_located_json(R"({"tags": ["survey", 3, "no_skip", null]})", "x.json");
  ASSERT_TRUE(r.has_value());
  Diagnostics diags;
  JsonReader reader("x.json", diags);
  const auto tags = reader.strings(*r, "tags", false);
  ASSERT_TRUE(tags.has_value());
  EXPECT_EQ(*tags, (std::vector<std::string>{"survey", "no_skip"}));
  EXPECT_EQ(diags.format_all(),
            "x.json:1:21: error: \"tags\" must hold strings, got a number\n"
            "x.json:1:35: error: \"tags\" must hold strings, got null\n");
  EXPECT_FALSE(reader.strings(*r, "missing", false).has_value());
}

}  // namespace
}  // namespace haven::core
