// The case study (paper Section 6) on the real S1000 model: the altitude-consistency alarm
// leaves {LIDAR, barometer, GPS} ambiguous and the Altitude Check is offered; flying it, the
// LIDAR does not follow the climb while the barometer and the GPS do → LIDAR BAD, others GOOD.
#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/diagnosis/reasoner.hpp"
#include "haven/fml/load.hpp"

namespace haven::diagnosis {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

class S1000 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto loaded =
        fml::load_compiled_model(std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/model.fml.yaml");
    ASSERT_TRUE(loaded.has_value()) << loaded.error().message << "\n"
                                    << loaded.error().details.format_all();
    model_ = new fml::CompiledModel(std::move(*loaded));
  }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static std::size_t fault(const char* id) {
    const std::size_t f = model_->fault_index(id);
    EXPECT_NE(f, fml::kNone) << id;
    return f;
  }
  static std::size_t test(const char* id) {
    const std::size_t t = model_->test_index(id);
    EXPECT_NE(t, fml::kNone) << id;
    return t;
  }
  static ProcedureRef altitude_check() {
    for (std::size_t r = 0; r < model_->refinements.size(); ++r)
      for (std::size_t p = 0; p < model_->refinements[r].procedures.size(); ++p)
        if (model_->refinements[r].procedures[p].id == "altitude_check") return {r, p};
    ADD_FAILURE() << "no altitude_check";
    return {};
  }
  static fml::CompiledModel* model_;
};
fml::CompiledModel* S1000::model_ = nullptr;

TEST_F(S1000, AltitudeAlarmLeavesTheThreeAltimetersAmbiguousAndOffersTheAltitudeCheck) {
  const fml::CompiledModel& m = *model_;
  Reasoner r(m, m.mode_index("auto"));
  r.set_result(test("tests.alt_consistency"), {TestResult::fail, 100});
  const Diagnosis d = r.diagnose(100);
  const std::size_t lidar = fault("autopilot.lidar.stuck");
  const std::size_t baro = fault("autopilot.baro.drift");
  const std::size_t gps = fault("autopilot.gps.alt_error");
  std::vector<std::size_t> altimeters = {lidar, baro, gps};
  std::sort(altimeters.begin(), altimeters.end());
  ASSERT_EQ(d.groups.size(), 1u);
  EXPECT_EQ(d.groups[0].faults, altimeters);
  ASSERT_FALSE(d.groups[0].procedures.empty());
  EXPECT_EQ(d.groups[0].procedures[0].procedure, altitude_check());
  EXPECT_GT(d.groups[0].procedures[0].information_gain_bits, 0);
  for (std::size_t f : altimeters) {
    EXPECT_EQ(d.faults[f].label, Label::suspect) << m.faults[f].id;
    EXPECT_TRUE(d.faults[f].single_fault_candidate) << m.faults[f].id;
  }
  EXPECT_THAT(d.inconsistent_tests, IsEmpty());
  EXPECT_EQ(d.diagnoses.size(), 3u);
}

TEST_F(S1000, AltitudeCheckShowsTheLidarDoesNotFollowTheClimb) {
  const fml::CompiledModel& m = *model_;
  Reasoner r(m, m.mode_index("auto"));
  r.set_result(test("tests.alt_consistency"), {TestResult::fail, 100});
  // The alarm latches: it stays FAIL while the procedure runs.
  r.set_result(test("tests.alt_consistency"), {TestResult::unknown, 101});
  r.set_active_procedures({altitude_check()});
  r.set_result(test("tests.ad_lidar_tracks_climb"), {TestResult::fail, 110});
  r.set_result(test("tests.ad_baro_tracks_climb"), {TestResult::pass, 110});
  r.set_result(test("tests.ad_gps_tracks_climb"), {TestResult::pass, 110});
  const Diagnosis d = r.diagnose(110);
  EXPECT_EQ(d.faults[fault("autopilot.lidar.stuck")].label, Label::bad);
  EXPECT_EQ(d.faults[fault("autopilot.baro.drift")].label, Label::good);
  EXPECT_EQ(d.faults[fault("autopilot.gps.alt_error")].label, Label::good);
  ASSERT_EQ(d.diagnoses.size(), 1u);
  EXPECT_THAT(d.diagnoses[0].faults, ElementsAre(fault("autopilot.lidar.stuck")));
  const std::size_t lidar_component = m.faults[fault("autopilot.lidar.stuck")].component;
  EXPECT_EQ(d.components[lidar_component], Label::bad);
  // The same results without the procedure running: the AD tests do not count.
  r.set_active_procedures({});
  EXPECT_FALSE(r.labels().bad.test(fault("autopilot.lidar.stuck")));
  EXPECT_TRUE(r.labels().suspect.test(fault("autopilot.baro.drift")));
}

TEST_F(S1000, DiagnosisOfTheModelEqualsTheIncrementalReasoner) {
  const fml::CompiledModel& m = *model_;
  DiagnosisInput in;
  in.mode = m.mode_index("auto");
  in.observations.resize(m.tests.size());
  in.observations[test("tests.alt_consistency")] = {TestResult::fail, 1};
  in.observations[test("tests.gps_fix_lost")] = {TestResult::pass, 1};
  ASSERT_TRUE(check_input(m, in).has_value());
  Reasoner r(m, in.mode);
  for (std::size_t t = 0; t < in.observations.size(); ++t) r.set_result(t, in.observations[t]);
  EXPECT_EQ(diagnose(m, in), r.diagnose(0));
}

}  // namespace
}  // namespace haven::diagnosis
