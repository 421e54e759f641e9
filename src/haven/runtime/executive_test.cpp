#include "haven/runtime/executive.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace haven::runtime {
namespace {

using planning::Position;
using planning::Step;
using planning::StepKind;

fml::CompiledModel model_with_altitude_check() {
  fml::CompiledModel m;
  fml::Refinement r;
  fml::Procedure p;
  p.id = "altitude_check";
  p.maneuver.climb_m = 4;
  p.maneuver.hold_s = 2;
  r.procedures.push_back(p);
  m.refinements.push_back(r);
  return m;
}

Step step(StepKind kind, std::string label, Position where, double speed = 3) {
  Step s;
  s.kind = kind;
  s.label = std::move(label);
  s.position = where;
  s.speed_mps = speed;
  return s;
}

planning::Plan validated(std::vector<Step> steps, planning::Terminal terminal) {
  planning::Plan p;
  p.steps = std::move(steps);
  p.terminal = terminal;
  p.validated = true;
  return p;
}

// A toy vehicle for the executive's tests: moves straight toward its command at the commanded
// speed (3 m/s horizontally, 1 m/s vertically by default); lands when descending to the ground.
struct ToyVehicle {
  VehicleEstimate e;
  double ground_m = 0;
  std::vector<double> altitudes;
  void apply(const VehicleCommand& c, double dt) {
    if (e.landed || c.kind == CommandKind::deploy_parachute) return;
    Position target = c.target;
    if (c.kind == CommandKind::land) target.alt_amsl_m = ground_m;
    const double dx = target.east_m - e.position.east_m, dy = target.north_m - e.position.north_m;
    const double d = std::hypot(dx, dy), v = (c.speed_mps > 0 ? c.speed_mps : 3) * dt;
    if (d > 0) {
      const double k = std::min(1.0, v / d);
      e.position.east_m += dx * k;
      e.position.north_m += dy * k;
    }
    const double dz = target.alt_amsl_m - e.position.alt_amsl_m;
    const double vz = (c.climb_mps > 0 ? c.climb_mps : 1) * dt;
    e.position.alt_amsl_m += std::clamp(dz, -vz, vz);
    if (c.kind == CommandKind::land && e.position.alt_amsl_m <= ground_m + 1e-9) e.landed = true;
    altitudes.push_back(e.position.alt_amsl_m);
  }
};

std::vector<ExecutiveEventKind> kinds(const std::vector<ExecutiveEvent>& events) {
  std::vector<ExecutiveEventKind> out;
  for (const auto& e : events) out.push_back(e.kind);
  return out;
}

std::vector<ExecutiveEvent> fly(Executive& exec, ToyVehicle& v, double from_s, double to_s) {
  std::vector<ExecutiveEvent> all;
  for (double t = from_s; t <= to_s; t += 0.1) {
    v.apply(exec.step(v.e, t), 0.1);
    for (auto& e : exec.take_events()) all.push_back(e);
  }
  return all;
}

TEST(Executive, FliesGotosThenLandsAndReportsEachStep) {
  const auto model = model_with_altitude_check();
  Executive exec(model);
  ToyVehicle v;
  v.e.position = {0, 0, 4};
  exec.offer(validated({step(StepKind::go_to, "w1", {30, 0, 4}),
                        step(StepKind::go_to, "pad3", {30, 40, 10}),
                        step(StepKind::land, "pad3", {30, 40, 0})},
                       planning::Terminal::divert),
             0);
  const auto events = fly(exec, v, 0, 60);
  using K = ExecutiveEventKind;
  EXPECT_EQ(kinds(events), (std::vector<K>{K::plan_adopted, K::step_started, K::step_completed,
                                           K::step_started, K::step_completed, K::step_started,
                                           K::landed, K::step_completed, K::plan_finished}));
  EXPECT_TRUE(exec.status().landed);
  EXPECT_NEAR(v.e.position.east_m, 30, 1.5);
  EXPECT_NEAR(v.e.position.north_m, 40, 1.5);
  EXPECT_EQ(exec.status().completed_labels, (std::vector<std::string>{"w1", "pad3", "pad3"}));
}

TEST(Executive, AltitudeCheckClimbsByTheModelsHeightHoldsAndComesBack) {
  const auto model = model_with_altitude_check();
  Executive exec(model);
  ToyVehicle v;
  v.e.position = {0, 0, 4};
  exec.offer(validated({step(StepKind::maneuver, "altitude_check", {0, 0, 4}),
                        step(StepKind::go_to, "w2", {10, 0, 4})},
                       planning::Terminal::mission_complete),
             0);
  bool running_seen = false;
  for (double t = 0; t < 30; t += 0.1) {
    v.apply(exec.step(v.e, t), 0.1);
    running_seen |= exec.status().procedure == std::optional<std::string>("altitude_check");
  }
  EXPECT_TRUE(running_seen);
  EXPECT_FALSE(exec.status().procedure.has_value());
  EXPECT_NEAR(*std::max_element(v.altitudes.begin(), v.altitudes.end()), 8.0, 0.5);
  EXPECT_TRUE(exec.status().finished);
}

TEST(Executive, NeverAdoptsAPlanThatWasNotValidated) {
  const auto model = model_with_altitude_check();
  Executive exec(model);
  auto plan =
      validated({step(StepKind::go_to, "w1", {30, 0, 4})}, planning::Terminal::mission_complete);
  plan.validated = false;
  exec.offer(plan, 0);
  ToyVehicle v;
  const auto events = fly(exec, v, 0, 1);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, ExecutiveEventKind::plan_rejected);
  EXPECT_FALSE(exec.status().has_plan);
}

TEST(Executive, ANewPlanWaitsUntilTheManeuverIsOver) {
  const auto model = model_with_altitude_check();
  Executive exec(model);
  ToyVehicle v;
  v.e.position = {0, 0, 4};
  exec.offer(validated({step(StepKind::maneuver, "altitude_check", {0, 0, 4}),
                        step(StepKind::go_to, "w2", {50, 0, 4})},
                       planning::Terminal::mission_complete),
             0);
  fly(exec, v, 0, 2);  // climbing now
  ASSERT_TRUE(exec.status().procedure.has_value());
  EXPECT_FALSE(exec.at_safe_point());
  exec.offer(validated({step(StepKind::go_to, "pad3", {0, 50, 10})}, planning::Terminal::divert),
             2.1);
  const auto events = fly(exec, v, 2.1, 40);
  const auto ended = std::find_if(events.begin(), events.end(), [](const auto& e) {
    return e.kind == ExecutiveEventKind::procedure_ended;
  });
  const auto adopted = std::find_if(events.begin(), events.end(), [](const auto& e) {
    return e.kind == ExecutiveEventKind::plan_adopted;
  });
  ASSERT_NE(ended, events.end());
  ASSERT_NE(adopted, events.end());
  EXPECT_LT(ended - events.begin(), adopted - events.begin());
  EXPECT_NEAR(v.e.position.north_m, 50, 1.5);
}

TEST(Executive, ParachuteIsFinal) {
  const auto model = model_with_altitude_check();
  Executive exec(model);
  ToyVehicle v;
  exec.offer(
      validated({step(StepKind::deploy, "parachute", {0, 0, 4})}, planning::Terminal::parachute),
      0);
  fly(exec, v, 0, 1);
  EXPECT_TRUE(exec.status().parachute);
  EXPECT_FALSE(exec.at_safe_point());
  exec.offer(
      validated({step(StepKind::go_to, "w1", {30, 0, 4})}, planning::Terminal::mission_complete),
      1);
  EXPECT_EQ(exec.step(v.e, 1.1).kind, CommandKind::deploy_parachute);
}

}  // namespace
}  // namespace haven::runtime
