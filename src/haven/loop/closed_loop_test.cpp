// The closed loop over the S1000 case study and its counterfactuals (examples/s1000/): each
// scenario says only what to fly and what goes wrong; the expected outcome below must come out
// of the monitors, the diagnosis, the Decision Maker and the executive.
#include "haven/loop/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/sim/scenario.hpp"

namespace haven::loop {
namespace {

using ::testing::HasSubstr;

std::string example(const std::string& name) {
  return std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/" + name;
}

RunResult fly_file(const std::string& name) {
  auto scenario = sim::load_scenario(example(name));
  if (!scenario) {
    ADD_FAILURE() << scenario.error().message;
    return {};
  }
  auto result = fly(*scenario);
  if (!result) {
    ADD_FAILURE() << result.error().message;
    return {};
  }
  return std::move(*result);
}

// The time of the first event of `kind` whose text contains `part`, or −1.
double first(const RunResult& r, const std::string& kind, const std::string& part = "") {
  for (const auto& e : r.events)
    if (e.kind == kind && e.text.find(part) != std::string::npos) return e.t_s;
  return -1;
}

std::string timeline(const RunResult& r) {
  std::string out;
  for (const auto& e : r.events) out += std::to_string(e.t_s) + " " + e.kind + " " + e.text + "\n";
  return out;
}

// The paper's Section 6: LIDAR stuck at 120 s → alarm → ambiguity {LIDAR, baro, GPS} → the
// Altitude Check at an allowed spot → LIDAR BAD → divert to the third (east) pad → landed on it
// with charge to spare; every adopted plan passes the validator again.
TEST(ClosedLoop, CaseStudyDiagnosesActivelyThenDivertsToTheThirdPad) {
  const auto r = fly_file("scenario.yaml");
  SCOPED_TRACE(timeline(r));
  const double fault = first(r, "fault_injected", "lidar");
  const double alarm = first(r, "test_failed", "alt_consistency");
  const double ambiguity = first(r, "ambiguity", "autopilot.lidar.stuck");
  const double ad_decision = first(r, "decision", "AD");
  const double check_start = first(r, "procedure_started", "altitude_check");
  const double check_end = first(r, "procedure_ended", "altitude_check");
  const double lidar_bad = first(r, "diagnosed", "autopilot.lidar.stuck");
  const double divert = first(r, "decision", "to EAST");
  const double landed = first(r, "landed");
  EXPECT_DOUBLE_EQ(fault, 120.0);
  EXPECT_GT(alarm, fault);
  EXPECT_LT(alarm, fault + 15);
  EXPECT_GE(ambiguity, alarm);
  EXPECT_GE(ad_decision, ambiguity);
  EXPECT_GT(check_start, ad_decision);
  EXPECT_GT(check_end, check_start);
  EXPECT_GE(lidar_bad, check_start);
  // Only the LIDAR is BAD once the climb has shown which altimeter does not follow.
  for (const auto& e : r.events)
    if (e.kind == "diagnosed") {
      EXPECT_THAT(e.text, ::testing::Not(HasSubstr("baro")));
    }
  EXPECT_GT(divert, 0);
  EXPECT_GT(landed, lidar_bad);
  EXPECT_EQ(r.outcome, Outcome::diverted);
  EXPECT_EQ(r.site, "EAST");
  // Inside the pad (420 m east, 60 m north of home), with charge to spare.
  EXPECT_LT(std::hypot(r.final_position.east_m - 420, r.final_position.north_m - 60), 3.0);
  EXPECT_GT(r.final_soc, 0.3);
  EXPECT_EQ(r.validator_violations, 0u);
  EXPECT_FALSE(r.adopted.empty());
  // The flown track is sampled once a second and ends on the ground.
  ASSERT_GT(r.track.size(), 100u);
  EXPECT_LT(r.track.back().alt_agl_m, 0.5);
}

TEST(ClosedLoop, TheSameScenarioAndSeedGiveTheSameRun) {
  const auto a = fly_file("scenario.yaml");
  const auto b = fly_file("scenario.yaml");
  EXPECT_EQ(timeline(a), timeline(b));
  ASSERT_EQ(a.track.size(), b.track.size());
  for (std::size_t i = 0; i < a.track.size(); ++i) {
    EXPECT_EQ(a.track[i].position, b.track[i].position);
    EXPECT_EQ(a.track[i].soc_fraction, b.track[i].soc_fraction);
  }
}

// --- counterfactuals (decision.md "The case study"; issue 8) ----------------------------------

TEST(Counterfactual, NoFaultFliesTheSurveyToTheEnd) {
  const auto r = fly_file("counterfactuals/no-fault.yaml");
  SCOPED_TRACE(timeline(r));
  EXPECT_EQ(r.outcome, Outcome::mission_complete);
  EXPECT_LT(first(r, "test_failed"), 0);
  EXPECT_EQ(r.validator_violations, 0u);
}

TEST(Counterfactual, NoFenceTakesTheSouthPad) {
  const auto r = fly_file("counterfactuals/no-fence.yaml");
  SCOPED_TRACE(timeline(r));
  EXPECT_EQ(r.outcome, Outcome::diverted);
  EXPECT_EQ(r.site, "SOUTH");
  EXPECT_LT(std::hypot(r.final_position.east_m - 50, r.final_position.north_m + 150), 3.0);
  EXPECT_EQ(r.validator_violations, 0u);
}

TEST(Counterfactual, ASpareLidarReconfiguresAndTheSurveyGoesOn) {
  const auto r = fly_file("counterfactuals/two-lidars.yaml");
  SCOPED_TRACE(timeline(r));
  EXPECT_GT(first(r, "recovery", "switch_to_spare_lidar"), 120);
  EXPECT_EQ(r.outcome, Outcome::mission_complete);
  EXPECT_EQ(r.validator_violations, 0u);
}

TEST(Counterfactual, AWeakBatteryLandsNow) {
  const auto r = fly_file("counterfactuals/weak-battery.yaml");
  SCOPED_TRACE(timeline(r));
  EXPECT_EQ(r.outcome, Outcome::landed_now);
  EXPECT_EQ(r.validator_violations, 0u);
}

TEST(Counterfactual, NowhereSafeDeploysTheParachute) {
  const auto r = fly_file("counterfactuals/nowhere-safe.yaml");
  SCOPED_TRACE(timeline(r));
  EXPECT_EQ(r.outcome, Outcome::parachute);
}

// Once the on-board side knows of an event (a ground message on arrival, a fault once diagnosed),
// a new plan must follow at once: within the next two decision cycles (the DM runs every 2 s),
// not at some later cycle the run would have had anyway.
void expect_replanned_after(const RunResult& r, double t_event_s) {
  constexpr double kTwoDecisionCyclesS = 4.0;
  std::vector<std::string> plans_after;
  for (const auto& e : r.events)
    if (e.kind == "decision" && e.t_s > t_event_s && e.t_s <= t_event_s + kTwoDecisionCyclesS)
      plans_after.push_back(e.text);
  EXPECT_FALSE(plans_after.empty()) << "no new plan within 4 s of t = " << t_event_s;
  EXPECT_EQ(r.validator_violations, 0u);
  EXPECT_NE(r.outcome, Outcome::unsafe);
  EXPECT_NE(r.outcome, Outcome::timeout);
}

TEST(Counterfactual, ASecondFaultDuringTheDiversionBringsANewPlan) {
  const auto r = fly_file("counterfactuals/second-fault.yaml");
  SCOPED_TRACE(timeline(r));
  const double gps = first(r, "fault_injected", "gps");
  ASSERT_GT(gps, 0);
  EXPECT_GT(first(r, "decision", "EAST"), 0);
  EXPECT_LT(first(r, "decision", "EAST"), gps);
  const double known = first(r, "diagnosed", "autopilot.gps.loss_of_fix");
  EXPECT_GT(known, gps);
  expect_replanned_after(r, known);  // from when the on-board side can know of it
  EXPECT_NE(r.outcome, Outcome::diverted) << "the plan made before the GPS loss was flown on";
}

TEST(Counterfactual, AVolumeReservedAcrossTheRouteBringsAPlanThatAvoidsIt) {
  const auto r = fly_file("counterfactuals/route-reserved.yaml");
  SCOPED_TRACE(timeline(r));
  const double reserved = first(r, "ground_message", "reserved");
  ASSERT_GT(reserved, 0);
  EXPECT_LT(first(r, "decision", "EAST"), reserved);
  expect_replanned_after(r, reserved);
  // The flown track never enters the reserved box after it was reserved (x 300…340, y 40…260).
  for (const auto& s : r.track) {
    if (s.t_s <= reserved + 2) continue;
    EXPECT_FALSE(s.position.east_m > 300 && s.position.east_m < 340 && s.position.north_m > 40 &&
                 s.position.north_m < 260)
        << "at t = " << s.t_s;
  }
}

TEST(Counterfactual, TheChosenPadClosedBringsAPlanThatDoesNotLandThere) {
  const auto r = fly_file("counterfactuals/pad-closed.yaml");
  SCOPED_TRACE(timeline(r));
  const double closed = first(r, "ground_message", "closed");
  ASSERT_GT(closed, 0);
  EXPECT_LT(first(r, "decision", "EAST"), closed);
  expect_replanned_after(r, closed);
  EXPECT_NE(r.site, "EAST");
}

}  // namespace
}  // namespace haven::loop
