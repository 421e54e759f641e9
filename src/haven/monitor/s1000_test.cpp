// The S1000 case study (paper, Section 6): the LIDAR freezes at t = 120 s, the altitude test
// fails a few seconds later, and the Altitude Check tells the LIDAR from barometer and GPS.
// Inputs are the example files: examples/s1000/monitors.c2po, traces/lidar_stuck.csv (made by
// make_trace.py) and model.fml.yaml.
#include <map>

#include <gtest/gtest.h>

#include "haven/fml/load.hpp"
#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"
#include "haven/monitor/replay.hpp"

namespace haven::monitor {
namespace {

const std::string kDir = std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/";

struct CaseStudy {
  Spec spec;
  std::vector<std::string> ids;
  std::map<std::string, std::vector<TestResult>> results;  // per test, per step
  std::map<std::string, std::vector<Truth>> verdicts;      // per formula, per step
};

CaseStudy run_case_study(bool with_model) {
  CaseStudy cs;
  // Each failure ends the case study (with the test failed): what follows needs the value.
  auto spec = read_spec(kDir + "monitors.c2po");
  EXPECT_TRUE(spec.has_value()) << (spec ? "" : spec.error().details.format_all());
  if (!spec) return cs;
  cs.spec = *spec;
  std::optional<fml::CompiledModel> model;
  if (with_model) {
    auto m = fml::load_compiled_model(kDir + "model.fml.yaml");
    EXPECT_TRUE(m.has_value()) << (m ? "" : m.error().message + m.error().details.format_all());
    if (!m) return cs;
    model = std::move(*m);
  }
  const auto types = input_types(cs.spec);
  auto trace = read_trace_csv(kDir + "traces/lidar_stuck.csv", &types);
  EXPECT_TRUE(trace.has_value()) << (trace ? "" : trace.error().details.format_all());
  if (!trace) return cs;
  auto mon = Monitor::create(cs.spec, model ? &*model : nullptr);
  EXPECT_TRUE(mon.has_value()) << (mon ? "" : mon.error().details.format_all());
  if (!mon) return cs;
  cs.ids = mon->test_ids();
  auto ok = replay(cs.spec, *trace, *mon, [&](std::int64_t) {
    for (const auto& v : mon->verdicts()) {
      auto& stream = cs.verdicts[cs.spec.formulas[v.formula].label];
      EXPECT_EQ(static_cast<std::int64_t>(stream.size()), v.step);
      stream.push_back(v.truth);
    }
    for (const auto& rec : mon->test_records())
      for (std::size_t t = 0; t < cs.ids.size(); ++t)
        cs.results[cs.ids[t]].push_back(rec.results[t]);
  });
  EXPECT_TRUE(ok.has_value());
  return cs;
}

std::int64_t first(const std::vector<TestResult>& v, TestResult r) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i] == r) return static_cast<std::int64_t>(i);
  return -1;
}
std::size_t count(const std::vector<TestResult>& v, TestResult r, std::size_t from = 0,
                  std::size_t to = 1u << 30) {
  std::size_t n = 0;
  for (std::size_t i = from; i < v.size() && i <= to; ++i) n += v[i] == r;
  return n;
}

class S1000 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { cs_ = new CaseStudy(run_case_study(true)); }
  static void TearDownTestSuite() { delete cs_; }
  static CaseStudy* cs_;
};
CaseStudy* S1000::cs_ = nullptr;

TEST_F(S1000, AltitudeTestFailsAFewSecondsAfterTheLidarSticks) {
  const auto& alt = cs_->results.at("tests.alt_consistency");
  ASSERT_EQ(alt.size(), 201u);
  EXPECT_EQ(count(alt, TestResult::fail, 0, 119), 0u) << "no false alarm before the fault";
  const std::int64_t fail_at = first(alt, TestResult::fail);
  EXPECT_GE(fail_at, 121);
  EXPECT_LE(fail_at, 125);
  // The model makes the test latching: it stays FAIL to the end.
  EXPECT_EQ(count(alt, TestResult::fail, static_cast<std::size_t>(fail_at)),
            alt.size() - static_cast<std::size_t>(fail_at));
  EXPECT_GT(count(alt, TestResult::pass, 10, 119), 100u);
}

TEST_F(S1000, AltitudeCheckSeparatesTheLidarFromBarometerAndGps) {
  const auto& lidar = cs_->results.at("tests.ad_lidar_tracks_climb");
  const auto& baro = cs_->results.at("tests.ad_baro_tracks_climb");
  const auto& gps = cs_->results.at("tests.ad_gps_tracks_climb");
  // Outside the procedure (steps 135..144) the active tests are UNKNOWN.
  for (const auto* r : {&lidar, &baro, &gps}) {
    EXPECT_EQ(count(*r, TestResult::unknown, 0, 134), 135u);
    EXPECT_EQ(count(*r, TestResult::unknown, 145), r->size() - 145);
  }
  EXPECT_GT(count(lidar, TestResult::fail, 135, 144), 0u);
  EXPECT_EQ(count(lidar, TestResult::pass), 0u);
  EXPECT_GT(count(baro, TestResult::pass, 135, 144), 0u);
  EXPECT_EQ(count(baro, TestResult::fail), 0u);
  EXPECT_GT(count(gps, TestResult::pass, 135, 144), 0u);
  EXPECT_EQ(count(gps, TestResult::fail), 0u);
}

TEST_F(S1000, EveryModelTestHasAResultAtEveryStep) {
  for (const auto& id : cs_->ids) EXPECT_EQ(cs_->results.at(id).size(), 201u) << id;
  EXPECT_GT(cs_->ids.size(), 4u);
  // unbound tests are UNKNOWN
  EXPECT_EQ(count(cs_->results.at("tests.imu_self_test"), TestResult::unknown), 201u);
}

TEST_F(S1000, HeadingPropertyHoldsThroughTheTurns) {
  const auto& hdg = cs_->verdicts.at("hdg_ok");
  ASSERT_EQ(hdg.size(), 201u);
  for (std::size_t i = 0; i < hdg.size(); ++i) EXPECT_EQ(hdg[i], Truth::yes) << "step " << i;
}

TEST(S1000WithoutModel, BoundTestsAloneGiveTheSameVerdicts) {
  const CaseStudy cs = run_case_study(false);
  // alt_consistency, gps_fix_lost and the three Altitude Check tests.
  ASSERT_EQ(cs.ids.size(), 5u);
  // The trace's GPS keeps its fix (one missing message is not two samples without fix).
  EXPECT_EQ(count(cs.results.at("tests.gps_fix_lost"), TestResult::fail), 0u);
  const auto& alt = cs.results.at("tests.alt_consistency");
  const std::int64_t fail_at = first(alt, TestResult::fail);
  EXPECT_GE(fail_at, 121);
  EXPECT_LE(fail_at, 125);
  EXPECT_GT(count(cs.results.at("tests.ad_lidar_tracks_climb"), TestResult::fail), 0u);
}

TEST(S1000Bindings, UnknownTestIdsAreErrorsWithSuggestions) {
  auto m = fml::load_compiled_model(kDir + "model.fml.yaml");
  ASSERT_TRUE(m.has_value());
  auto spec = parse_spec(
      "INPUT a: bool; ad_active_altitude_check: bool;\nFTSPEC f: a;\n"
      "TESTS\n  tests.alt_consistancy: f;\n  tests.ad_lidar_tracks_climb: f;\n",
      "b.mon");
  ASSERT_TRUE(spec.has_value());
  auto diag = validate_bindings(*spec, *m);
  ASSERT_EQ(diag.error_count(), 1u) << diag.format_all();
  EXPECT_EQ(diag.items()[0].location.line, 4u);
  EXPECT_NE(diag.items()[0].hint.find("tests.alt_consistency"), std::string::npos);
  auto mon = Monitor::create(*spec, &*m);
  ASSERT_FALSE(mon.has_value());
  EXPECT_EQ(mon.error().kind, core::ErrorKind::invalid);
}

TEST(S1000Bindings, ActiveTestsNeedTheirProcedureSignal) {
  auto m = fml::load_compiled_model(kDir + "model.fml.yaml");
  ASSERT_TRUE(m.has_value());
  auto spec =
      parse_spec("INPUT a: bool;\nFTSPEC f: a;\nTESTS tests.ad_gps_tracks_climb: f;\n", "b.mon");
  ASSERT_TRUE(spec.has_value());
  auto diag = validate_bindings(*spec, *m);
  ASSERT_EQ(diag.error_count(), 1u);
  EXPECT_NE(diag.items()[0].message.find("ad_active_altitude_check"), std::string::npos);
}

}  // namespace
}  // namespace haven::monitor
