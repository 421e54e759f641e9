// Properties of the S1000+ example model (examples/s1000/model.fml.yaml), checked on the
// compiled matrices rather than assumed: the passive tests leave the three altitude faults
// indistinguishable in mode auto, and the Altitude Check's active tests separate them.
#include <algorithm>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/fml/compiled_json.hpp"
#include "haven/fml/export.hpp"
#include "haven/fml/load.hpp"

namespace haven::fml {
namespace {

using ::testing::Contains;
using ::testing::Not;
using ::testing::UnorderedElementsAre;

const std::string kModel = std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/model.fml.yaml";
const std::vector<std::string> kAltitudeFaults = {"autopilot.lidar.stuck", "autopilot.baro.drift",
                                                  "autopilot.gps.alt_error"};

class S1000 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto r = load_model_file(kModel, &warnings_);
    ASSERT_TRUE(r.has_value()) << r.error().message << "\n" << r.error().details.format_all();
    compilation_ = new Compilation(std::move(*r));
  }
  static void TearDownTestSuite() {
    delete compilation_;
    compilation_ = nullptr;
  }
  const CompiledModel& m() const { return compilation_->model; }
  std::size_t fault(const std::string& id) const {
    const std::size_t f = m().fault_index(id);
    EXPECT_NE(f, kNone) << id;
    return f;
  }
  std::size_t test(const std::string& id) const {
    const std::size_t t = m().test_index(id);
    EXPECT_NE(t, kNone) << id;
    return t;
  }
  // The row of fault f in `mode`: the observable tests (passive only, or all) that detect it.
  std::vector<std::size_t> row(std::size_t f, const std::string& mode, bool with_active) const {
    const auto& mm = m().matrices[m().mode_index(mode)];
    std::vector<std::size_t> out;
    for (std::size_t t = 0; t < m().tests.size(); ++t)
      if (mm.observable[t] && (with_active || !m().tests[t].active) && mm.cover[t].test(f))
        out.push_back(t);
    return out;
  }
  std::vector<std::string> function_ids(const std::vector<std::size_t>& fs) const {
    std::vector<std::string> out;
    for (std::size_t f : fs) out.push_back(m().functions[f].id);
    return out;
  }

  static inline Compilation* compilation_ = nullptr;
  static inline core::Diagnostics warnings_;
};

TEST_F(S1000, LoadsWithoutErrorsOrWarnings) {
  EXPECT_TRUE(warnings_.empty()) << warnings_.format_all();
  EXPECT_EQ(m().modes, (std::vector<std::string>{"ground", "auto", "manual", "land"}));
  for (const char* v : {"alt_agl_m", "climb_rate_mps", "ground_speed_mps"})
    EXPECT_TRUE(std::any_of(m().variables.begin(), m().variables.end(), [&](const Variable& x) {
      return x.id == v;
    })) << v;
  for (const char* f : {"fly", "navigation", "precision_altitude", "propulsion", "power_regulation",
                        "regulation_a", "regulation_b", "survey", "communication"})
    EXPECT_NE(m().function_index(f), kNone) << f;
  EXPECT_EQ(m().functions[m().function_index("power_regulation")].gate, Gate::any);
  EXPECT_NE(fault("autopilot.lidar.dropout"), kNone);
  EXPECT_NE(fault("power.main_battery.weak"), kNone);
  // Eight ESC + motor pairs.
  for (int k = 1; k <= 8; ++k) {
    EXPECT_NE(fault("propulsion.motor" + std::to_string(k) + ".failed"), kNone);
    EXPECT_NE(fault("propulsion.esc" + std::to_string(k) + ".failed"), kNone);
  }
}

TEST_F(S1000, PassiveTestsLeaveTheAltimetersAmbiguousInAuto) {
  const auto lidar = row(fault(kAltitudeFaults[0]), "auto", false);
  const auto baro = row(fault(kAltitudeFaults[1]), "auto", false);
  const auto gps = row(fault(kAltitudeFaults[2]), "auto", false);
  ASSERT_FALSE(lidar.empty());
  EXPECT_EQ(lidar, baro);
  EXPECT_EQ(lidar, gps);
  EXPECT_EQ(lidar, std::vector<std::size_t>{test("tests.alt_consistency")});
  // Exactly these three share that row: the paper's three-element ambiguity group.
  std::set<std::string> sharing;
  for (std::size_t f = 0; f < m().faults.size(); ++f)
    if (row(f, "auto", false) == lidar) sharing.insert(m().faults[f].id);
  EXPECT_EQ(sharing, std::set<std::string>(kAltitudeFaults.begin(), kAltitudeFaults.end()));
  // The exporter's grouping agrees.
  bool found = false;
  for (const auto& g : ambiguity_groups(m(), m().mode_index("auto"), false))
    if (g.size() == 3 && m().faults[g[0]].id.starts_with("autopilot.")) found = true;
  EXPECT_TRUE(found);
}

TEST_F(S1000, AltitudeCheckSeparatesTheAltimeters) {
  std::set<std::vector<std::size_t>> rows;
  for (const auto& id : kAltitudeFaults) rows.insert(row(fault(id), "auto", true));
  EXPECT_EQ(rows.size(), 3U);
  // Each active test covers exactly one member of the group.
  const auto& mm = m().matrices[m().mode_index("auto")];
  for (const char* t :
       {"tests.ad_lidar_tracks_climb", "tests.ad_baro_tracks_climb", "tests.ad_gps_tracks_climb"}) {
    EXPECT_TRUE(m().tests[test(t)].active) << t;
    std::size_t members = 0;
    for (const auto& id : kAltitudeFaults) members += mm.cover[test(t)].test(fault(id)) ? 1 : 0;
    EXPECT_EQ(members, 1U) << t;
  }
}

TEST_F(S1000, AltitudeCheckRefinementAsInThePaper) {
  ASSERT_EQ(m().refinements.size(), 1U);
  const Refinement& r = m().refinements[0];
  std::set<std::size_t> group(r.group.begin(), r.group.end());
  std::set<std::size_t> want;
  for (const auto& id : kAltitudeFaults) want.insert(fault(id));
  EXPECT_EQ(group, want);
  ASSERT_EQ(r.procedures.size(), 1U);
  const Procedure& p = r.procedures[0];
  EXPECT_EQ(p.id, "altitude_check");
  EXPECT_DOUBLE_EQ(p.maneuver.climb_m, 4);
  EXPECT_DOUBLE_EQ(p.cost, 1);
  EXPECT_EQ(p.conditions.modes, std::vector<std::size_t>{m().mode_index("auto")});
  EXPECT_EQ(p.conditions.at_waypoint_tag, std::optional<std::string>("ad_allowed"));
  EXPECT_EQ(p.conditions.variables.at("alt_agl_m"), (Range{2.0, std::nullopt}));
  EXPECT_EQ(p.conditions.variables.at("ground_speed_mps"), (Range{std::nullopt, 1.0}));
  EXPECT_EQ(p.enables.size(), 3U);
}

TEST_F(S1000, AltitudeConsistencyIsNotObservableOnTheGround) {
  const std::size_t t = test("tests.alt_consistency");
  EXPECT_FALSE(m().matrices[m().mode_index("ground")].observable[t]);
  EXPECT_TRUE(m().matrices[m().mode_index("land")].observable[t]);
}

TEST_F(S1000, EveryFaultIsDetectedAndEveryTestCanFail) {
  std::vector<bool> detected(m().faults.size(), false), fails(m().tests.size(), false);
  for (const auto& mm : m().matrices)
    for (std::size_t t = 0; t < m().tests.size(); ++t)
      mm.cover[t].for_each([&](std::size_t f) {
        detected[f] = true;
        fails[t] = true;
      });
  for (std::size_t f = 0; f < m().faults.size(); ++f) EXPECT_TRUE(detected[f]) << m().faults[f].id;
  for (std::size_t t = 0; t < m().tests.size(); ++t) EXPECT_TRUE(fails[t]) << m().tests[t].id;
}

TEST_F(S1000, AlarmWindowOfTheBarometerDriftByHand) {
  // drift → alt_wrong [0, 5] → baro_alt port → wire → nav.baro_alt → pairwise disagreement
  // [1, 3] → alt_consistency: earliest 0 + 1, latest 5 + 3.
  const auto& mm = m().matrices[m().mode_index("auto")];
  const auto it = std::find_if(mm.windows.begin(), mm.windows.end(), [&](const AlarmWindow& w) {
    return w.test == test("tests.alt_consistency") && w.fault == fault("autopilot.baro.drift");
  });
  ASSERT_NE(it, mm.windows.end());
  EXPECT_DOUBLE_EQ(it->earliest_s, 1.0);
  EXPECT_DOUBLE_EQ(it->latest_s, 8.0);
}

TEST_F(S1000, LidarLossTakesPrecisionAltitudeAndRaisesTheFloor) {
  const auto& ff = m().fault_functions[fault("autopilot.lidar.stuck")];
  EXPECT_THAT(function_ids(ff.lost), Contains("precision_altitude"));
  EXPECT_THAT(function_ids(ff.lost), Contains("survey"));
  EXPECT_THAT(function_ids(ff.lost), Not(Contains("fly")));
  bool floor = false;
  for (const auto& i : m().impacts)
    if (i.faults == std::vector<std::size_t>{fault("autopilot.lidar.stuck")}) {
      EXPECT_THAT(function_ids(i.lost), Contains("precision_altitude"));
      ASSERT_TRUE(i.restrict.count("alt_agl_m"));
      EXPECT_DOUBLE_EQ(*i.restrict.at("alt_agl_m").min, 9.144);
      floor = true;
    }
  EXPECT_TRUE(floor);
}

TEST_F(S1000, BaroAndGpsAltitudeFaultsOnlyDegradeNavigation) {
  for (const char* id : {"autopilot.baro.drift", "autopilot.gps.alt_error"}) {
    const auto& ff = m().fault_functions[fault(id)];
    EXPECT_THAT(function_ids(ff.lost), Not(Contains("navigation"))) << id;
    EXPECT_THAT(function_ids(ff.degraded), Contains("navigation")) << id;
    bool restricted = false;
    for (const auto& i : m().impacts)
      if (i.faults == std::vector<std::size_t>{fault(id)})
        restricted = i.restrict.count("alt_agl_m") > 0;
    EXPECT_TRUE(restricted) << id;
  }
}

TEST_F(S1000, OneMotorDegradesPropulsionAndRestrictsClimb) {
  for (int k = 1; k <= 8; ++k) {
    for (const std::string kind : {"motor", "esc"}) {
      const std::string id = "propulsion." + kind + std::to_string(k) + ".failed";
      const auto& ff = m().fault_functions[fault(id)];
      EXPECT_THAT(function_ids(ff.degraded), Contains("propulsion")) << id;
      EXPECT_THAT(function_ids(ff.degraded), Contains("fly")) << id;
      EXPECT_THAT(function_ids(ff.lost), Not(Contains("propulsion"))) << id;
      bool climb = false;
      for (const auto& i : m().impacts)
        if (i.faults == std::vector<std::size_t>{fault(id)} && i.restrict.count("climb_rate_mps"))
          climb = i.restrict.at("climb_rate_mps").max.has_value();
      EXPECT_TRUE(climb) << id;
    }
  }
}

TEST_F(S1000, OneRegulatorIsNotEnoughToLoseTheAvionics) {
  for (const char* id : {"power.regulator_a.failed", "power.regulator_b.failed"}) {
    const auto& ff = m().fault_functions[fault(id)];
    EXPECT_THAT(function_ids(ff.degraded), Contains("power_regulation")) << id;
    EXPECT_THAT(function_ids(ff.lost), Not(Contains("power_regulation"))) << id;
    EXPECT_THAT(function_ids(ff.lost), Not(Contains("attitude_control"))) << id;
  }
}

TEST_F(S1000, WeakBatteryLimitsClimbAndHasTheBackupRecovery) {
  const std::size_t weak = fault("power.main_battery.weak");
  bool limited = false;
  for (const auto& i : m().impacts)
    if (i.faults == std::vector<std::size_t>{weak})
      limited = i.restrict.at("climb_rate_mps").max.has_value();
  EXPECT_TRUE(limited);
  ASSERT_FALSE(m().recoveries.empty());
  const Recovery& r = m().recoveries[0];
  EXPECT_EQ(r.id, "backup_battery");
  EXPECT_EQ(r.trigger, std::vector<std::size_t>{weak});
  EXPECT_TRUE(r.once);
  EXPECT_TRUE(r.restrict.at("climb_rate_mps").max.has_value());
  EXPECT_THAT(function_ids(r.restores), Contains("power_supply"));
}

TEST_F(S1000, CompiledJsonRoundTripsAndIsDeterministic) {
  const std::string json = to_json(m());
  auto back = compiled_model_from_json(json, "s1000.json");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(to_json(*back), json);
  auto again = load_model_file(kModel);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(to_json(again->model), json);
}

TEST_F(S1000, DmatrixCsvHasOneRowPerObservableTest) {
  const std::size_t ground = m().mode_index("ground");
  const std::string csv = dmatrix_csv(m(), ground);
  std::size_t lines = std::count(csv.begin(), csv.end(), '\n');
  std::size_t observable = std::count(m().matrices[ground].observable.begin(),
                                      m().matrices[ground].observable.end(), true);
  EXPECT_EQ(lines, observable + 1);
  EXPECT_TRUE(csv.starts_with("test,active,power.main_battery.weak,"));
  EXPECT_EQ(csv.find("tests.alt_consistency"), std::string::npos);  // not observable on ground
}

}  // namespace
}  // namespace haven::fml
