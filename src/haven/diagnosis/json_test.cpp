#include "haven/diagnosis/json.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <rapidcheck/gtest.h>

#include "haven/diagnosis/reasoner.hpp"
#include "haven/diagnosis/test_model.hpp"

namespace haven::diagnosis {
namespace {

using ::testing::HasSubstr;

fml::CompiledModel model_with_procedure() {
  auto model = testing::model_from_rows({"1100", "1010", "1001", "0000"});
  for (std::size_t t = 1; t < 4; ++t) model.tests[t].active = true;
  fml::Procedure check;
  check.id = "check";
  check.enables = {1, 2, 3};
  check.cost = 2;
  model.refinements.push_back({{0, 1, 2}, {check}});
  return model;
}

DiagnosisInput input_of(std::vector<TestResult> results) {
  DiagnosisInput in;
  for (TestResult r : results) in.observations.push_back({r, 0});
  return in;
}

TEST(DiagnosisJson, NamesEverythingByIdAndRecommendsTheBestProcedure) {
  const auto model = model_with_procedure();
  const Diagnosis d = diagnose(model, input_of({TestResult::fail}));
  const auto j = nlohmann::json::parse(to_json(d, model));
  EXPECT_EQ(j["format"], "haven-diagnosis");
  EXPECT_EQ(j["mode"], "m0");
  EXPECT_EQ(j["faults"][0]["id"], "F1");
  EXPECT_EQ(j["faults"][0]["label"], "SUSPECT");
  EXPECT_EQ(j["faults"][3]["label"], "UNKNOWN");
  EXPECT_EQ(j["groups"][0]["faults"], nlohmann::json({"F1", "F2", "F3"}));
  EXPECT_EQ(j["groups"][0]["procedures"][0]["id"], "check");
  EXPECT_EQ(j["recommended_procedure"]["id"], "check");
  EXPECT_EQ(j["recommended_procedure"]["group"], 0);
  EXPECT_EQ(j["diagnoses"]["status"], "complete");
  EXPECT_EQ(j["diagnoses"]["items"].size(), 3u);
  EXPECT_EQ(j["tests"][1]["result"], "UNKNOWN");
}

TEST(DiagnosisJson, NoSplittableGroupMeansNoRecommendation) {
  const auto model = model_with_procedure();
  const Diagnosis d = diagnose(model, input_of({TestResult::pass}));
  EXPECT_FALSE(recommended_procedure(d).has_value());
  EXPECT_TRUE(nlohmann::json::parse(to_json(d, model))["recommended_procedure"].is_null());
}

TEST(DiagnosisJson, ReadingRejectsForeignDocumentsAndUnknownIds) {
  const auto model = model_with_procedure();
  EXPECT_EQ(diagnosis_from_json("{", model).error().kind, core::ErrorKind::parse);
  EXPECT_THAT(diagnosis_from_json(R"({"format": "x", "version": 1})", model).error().message,
              HasSubstr("not a diagnosis"));
  std::string text = to_json(diagnose(model, input_of({TestResult::fail})), model);
  text.replace(text.find("\"F2\""), 4, "\"F9\"");
  EXPECT_THAT(diagnosis_from_json(text, model).error().message, HasSubstr("unknown fault 'F9'"));
}

RC_GTEST_PROP(DiagnosisJsonProperty, WrittenDocumentReadsBackEqual, ()) {
  auto model = model_with_procedure();
  for (auto& f : model.faults) f.prior = *rc::gen::inRange(1, 999) / 1000.0;
  DiagnosisInput in;
  for (std::size_t t = 0; t < 4; ++t)
    in.observations.push_back(
        {*rc::gen::element(TestResult::pass, TestResult::fail, TestResult::unknown), 1.25});
  if (*rc::gen::arbitrary<bool>()) in.active_procedures = {{0, 0}};
  in.t_s = 3.5;
  const Diagnosis d = diagnose(model, in);
  const auto back = diagnosis_from_json(to_json(d, model), model);
  RC_ASSERT(back.has_value());
  RC_ASSERT(*back == d);
}

}  // namespace
}  // namespace haven::diagnosis
