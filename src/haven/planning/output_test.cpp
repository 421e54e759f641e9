// The plan JSON reader (docs/formats/plan-json.md): what `haven validate` reads back.
#include "haven/planning/output.hpp"

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::planning {
namespace {

std::string plan_with_step(const std::string& step) {
  return R"({"format": "haven-plan", "terminal": "land_now", "validated": true,
             "start": {"east_m": 0, "north_m": 0, "alt_amsl_m": 14, "t_s": 0, "soc_fraction": 0.5},
             "steps": [)" +
         step + "]}";
}

TEST(PlanJson, ReadsAStepBack) {
  auto p = parse_plan_json(plan_with_step(R"({"kind": "land", "schema": "LI", "label": "below",
      "east_m": 1, "north_m": 2, "alt_amsl_m": 10, "t_s": 5, "emergency": true})"),
                           "p.json", nullptr);
  ASSERT_TRUE(p) << p.error().message;
  ASSERT_EQ(p->steps.size(), 1u);
  EXPECT_EQ(p->steps[0].kind, StepKind::land);
  EXPECT_EQ(p->steps[0].label, "below");
  EXPECT_TRUE(p->steps[0].emergency);
  EXPECT_TRUE(p->validated);
}

// A field of the wrong type is a reported error, never an exception (the fuzz find kept in
// tests/fuzz/crashes/plan_json/): every such field is named, all in one run.
TEST(PlanJson, FieldsOfTheWrongTypeAreErrorsNotExceptions) {
  auto p = parse_plan_json(plan_with_step(R"({"kind": 3, "schema": "LI", "label": 5,
      "east_m": 1, "north_m": 2, "alt_amsl_m": 10, "t_s": 5, "survey": "yes"})"),
                           "p.json", nullptr);
  ASSERT_FALSE(p);
  std::string all;
  for (const auto& d : p.error().details.items()) all += d.message + "\n";
  EXPECT_THAT(all, ::testing::HasSubstr("'kind' must be a string"));
  EXPECT_THAT(all, ::testing::HasSubstr("'label' must be a string"));
  EXPECT_THAT(all, ::testing::HasSubstr("'survey' must be true or false"));
  EXPECT_FALSE(parse_plan_json(R"({"format": 7})", "p.json", nullptr));
}

}  // namespace
}  // namespace haven::planning
