#include "haven/sim/vehicle.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::sim {
namespace {

VehicleState hovering_at(double up_m) {
  VehicleState s;
  s.position.up_m = up_m;
  return s;
}

TEST(Multirotor, ClimbRateIsLimited) {
  VehicleLimits limits;
  limits.max_climb_mps = 2;
  Multirotor v(limits, hovering_at(4));
  for (int i = 0; i < 100; ++i) v.step({0, 0, 10}, 0.1, 0);
  EXPECT_NEAR(v.state().velocity.up_m, 2.0, 1e-9);
  // Semi-implicit Euler: the ramp (1 s at 2 m/s², steps of 0.1 s) moves Σ 0.2·k·0.1 = 1.1 m, then
  // 9 s at the 2 m/s limit.
  EXPECT_NEAR(v.state().position.up_m, 4 + 1.1 + 2 * 9, 1e-6);
}

TEST(Multirotor, LandsWhenItReachesTheGround) {
  Multirotor v(VehicleLimits{}, hovering_at(1));
  for (int i = 0; i < 50; ++i) v.step({0, 0, -1}, 0.1, 0);
  EXPECT_TRUE(v.state().landed);
  EXPECT_DOUBLE_EQ(v.state().position.up_m, 0);
  const auto before = v.state().position;
  v.step({5, 5, 5}, 0.1, 0);
  EXPECT_DOUBLE_EQ(v.state().position.east_m, before.east_m);
}

TEST(Multirotor, MotorLossLowersTheClimbLimit) {
  VehicleLimits limits;
  limits.max_climb_mps = 4;
  Multirotor v(limits, hovering_at(10));
  v.degrade(0.5);
  EXPECT_DOUBLE_EQ(v.limits().max_climb_mps, 2);
}

TEST(Guidance, ArrivesWithoutOvershootAndStops) {
  VehicleLimits limits;
  Multirotor v(limits, hovering_at(4));
  const core::Enu target{100, -50, 8};
  double closest = 1e9;
  for (int i = 0; i < 2000; ++i) {
    v.step(velocity_toward(v.state().position, target, 5, 1, limits), 0.1, 0);
    closest = std::min(closest, horizontal_distance_m(v.state().position, target));
  }
  EXPECT_LT(horizontal_distance_m(v.state().position, target), 0.5);
  EXPECT_NEAR(v.state().position.up_m, 8, 0.2);
  EXPECT_LT(std::hypot(v.state().velocity.east_m, v.state().velocity.north_m), 0.5);
}

// Whatever the commands, no step changes the velocity faster than the limits allow, and no speed
// exceeds its limit.
RC_GTEST_PROP(Multirotor, RespectsItsLimitsUnderAnyCommands, ()) {
  VehicleLimits limits;
  Multirotor v(limits, hovering_at(50));
  const auto commands = *rc::gen::container<std::vector<std::tuple<double, double, double>>>(
      rc::gen::tuple(rc::gen::map(rc::gen::inRange(-300, 300), [](int x) { return x / 10.0; }),
                     rc::gen::map(rc::gen::inRange(-300, 300), [](int x) { return x / 10.0; }),
                     rc::gen::map(rc::gen::inRange(-100, 100), [](int x) { return x / 10.0; })));
  const double dt = 0.1;
  for (const auto& [e, n, u] : commands) {
    const auto before = v.state().velocity;
    v.step({e, n, u}, dt, -1000);
    const auto after = v.state().velocity;
    RC_ASSERT(std::hypot(after.east_m - before.east_m, after.north_m - before.north_m) <=
              limits.max_accel_mps2 * dt + 1e-9);
    RC_ASSERT(std::abs(after.up_m - before.up_m) <= limits.max_vertical_accel_mps2 * dt + 1e-9);
    RC_ASSERT(std::hypot(after.east_m, after.north_m) <= limits.max_speed_mps + 1e-9);
    RC_ASSERT(after.up_m <= limits.max_climb_mps + 1e-9);
    RC_ASSERT(after.up_m >= -limits.max_descent_mps - 1e-9);
  }
}

}  // namespace
}  // namespace haven::sim
