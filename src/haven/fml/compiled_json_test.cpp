// The compiled JSON document: round trip, and rejection of corrupt or foreign documents.
#include "haven/fml/compiled_json.hpp"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "haven/fml/load.hpp"

namespace haven::fml {
namespace {

using ::testing::HasSubstr;

std::string small_json() {
  auto r = load_model_text(
      "fml: 1\nsystem: s\nmodes: [a, b]\nvariables: {v_m: {unit: m, min: 0}}\n"
      "components:\n  - id: c\n    faults: [{id: f, prior: 0.5}, g]\n"
      "    anomalies: [{id: x, causes: [f], delay_s: [1, .inf]}]\n"
      "    tests: [{id: t, causes: [x, g]}, {id: ad, causes: [g], active: true, latching: true}]\n"
      "functions: [{id: top, any: [l]}, {id: l, implemented_by: [c]}]\n"
      "impacts: [{faults: [c.f], functions: {lost: [l]}, restrict: {v_m: {max: 3}}, force_mode: "
      "b}]\n"
      "refinements:\n  - group: [c.f, c.g]\n    procedures: [{id: p, enables: [c.ad], "
      "requires: {mode: [a], v_m: {min: 1}, at_waypoint_tag: ok}, max_uses: 2}]\n"
      "recoveries: [{id: r, trigger: [c.g], result_mode: a, restores: [l], once: true}]\n",
      "m.fml.yaml", nullptr, IncludeReader{});
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().details.format_all());
  return r ? to_json(r->model) : std::string();
}

TEST(FmlCompiledJson, RoundTripKeepsEverything) {
  const std::string json = small_json();
  auto m = compiled_model_from_json(json, "x.json");
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(to_json(*m), json);
  EXPECT_EQ(m->faults[0].prior, 0.5);
  EXPECT_FALSE(m->faults[1].prior.has_value());
  EXPECT_TRUE(m->tests[1].latching);
  EXPECT_EQ(m->variables[0].max, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m->impacts[0].force_mode, std::optional<std::size_t>(1));
  EXPECT_EQ(m->refinements[0].procedures[0].max_uses, 2U);
  EXPECT_EQ(m->refinements[0].procedures[0].conditions.at_waypoint_tag, "ok");
  EXPECT_EQ(m->recoveries[0].result_mode, std::optional<std::size_t>(0));
  // The unbounded delay survives as null → +inf.
  bool unbounded = false;
  for (const auto& w : m->matrices[0].windows) unbounded = unbounded || std::isinf(w.latest_s);
  EXPECT_TRUE(unbounded);
}

core::Error reject(const std::string& json) {
  auto m = compiled_model_from_json(json, "x.json");
  EXPECT_FALSE(m.has_value());
  return m ? core::Error{} : m.error();
}

TEST(FmlCompiledJson, RejectsCorruptDocuments) {
  using Json = nlohmann::json;
  const Json good = Json::parse(small_json());
  EXPECT_EQ(reject("{not json").kind, core::ErrorKind::parse);
  EXPECT_THAT(reject("[1, 2]").message, HasSubstr("expected a JSON object"));
  {
    Json j = good;
    j["format"] = "something-else";
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("not a compiled FML model"));
  }
  {
    Json j = good;
    j["schema_version"] = 99;
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("unsupported schema version 99"));
  }
  {
    Json j = good;
    j["matrices"][0]["cover"][0] = Json::array({7});
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("/matrices/0/cover/0/0: index 7 out of range"));
  }
  {
    Json j = good;
    j.erase("tests");
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("missing member 'tests'"));
  }
  {
    Json j = good;
    j["functions"][1]["parent"] = nullptr;  // the child no longer names its parent
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("child does not name this parent"));
  }
  {
    Json j = good;
    j["matrices"].erase(1);
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("expected one matrix per mode"));
  }
  {
    Json j = good;
    j["faults"][0]["prior"] = 2;
    EXPECT_THAT(reject(j.dump()).message, HasSubstr("expected a probability"));
  }
}

TEST(FmlCompiledJson, LoadCompiledModelDetectsTheFormatByContent) {
  const auto dir = std::filesystem::temp_directory_path() / "haven_fml_json_test";
  std::filesystem::create_directories(dir);
  const auto json_path = dir / "model.txt";  // the name says nothing
  {
    std::ofstream(json_path) << small_json();
  }
  auto m = load_compiled_model(json_path);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->faults.size(), 2U);
  const auto yaml_path = dir / "model2.txt";
  {
    std::ofstream(yaml_path) << "{fml: 1, system: s, modes: [a]}\n";
  }  // flow YAML, not JSON
  auto y = load_compiled_model(yaml_path);
  ASSERT_TRUE(y.has_value()) << y.error().message;
  EXPECT_EQ(y->modes, std::vector<std::string>{"a"});
  const auto bad_path = dir / "model3.txt";
  {
    std::ofstream(bad_path) << "fml: 1\nsystem: s\nmodes: [a]\ncomponents: [{id: c, faults: [f], "
                               "tests: [{id: t, causes: [g]}]}]\n";
  }
  auto b = load_compiled_model(bad_path);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().kind, core::ErrorKind::invalid);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace haven::fml
