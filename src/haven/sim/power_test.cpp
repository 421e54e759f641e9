#include "haven/sim/power.hpp"

#include <gtest/gtest.h>

namespace haven::sim {
namespace {

// A 2 kg quadcopter: the published 3S pack can deliver its ~360 W hover (an S1000 needs a 6S).
prognostics::RotorcraftParams small_quad() {
  prognostics::RotorcraftParams p;
  p.mass_kg = 2.0;
  p.rotor_count = 4;
  p.rotor_radius_m = 0.12;
  p.hover_efficiency = 0.4;
  p.climb_efficiency = 0.5;
  p.drag_area_m2 = 0.1;
  p.avionics_power_w = 30;
  return p;
}

prognostics::BatteryParams sierra_pack() {
  prognostics::BatteryParams b;
  b.form = prognostics::BatteryForm::parametric;
  b.parametric = prognostics::sierra_2019_3s();
  return b;
}

TEST(PowerPlant, HoverDrainsTheBatteryAtTheHoverPower) {
  PowerPlant plant(small_quad(), sierra_pack(), 1.0);
  const double hover_w = prognostics::PowerModel(small_quad()).hover_power_w();
  for (int i = 0; i < 600; ++i) plant.step(0, 0, 0.1);
  // Energy bookkeeping of the parametric form: ΔSoC = P·t / E.
  EXPECT_NEAR(1.0 - plant.state().soc_fraction, hover_w * 60 / sierra_pack().parametric.energy_j,
              1e-6);
  EXPECT_NEAR(plant.state().power_w, hover_w, 1e-9);
}

TEST(PowerPlant, WeakBatteryDrainsFaster) {
  PowerPlant healthy(small_quad(), sierra_pack(), 0.9), weak(small_quad(), sierra_pack(), 0.9);
  weak.weaken_battery(0.5, 2.0);
  for (int i = 0; i < 100; ++i) {
    healthy.step(3, 0, 0.1);
    weak.step(3, 0, 0.1);
  }
  EXPECT_LT(weak.state().soc_fraction, healthy.state().soc_fraction);
  EXPECT_LT(weak.state().voltage_v, healthy.state().voltage_v);
}

TEST(PowerPlant, LosingAMotorCostsHoverPower) {
  PowerPlant healthy(small_quad(), sierra_pack(), 0.9), damaged(small_quad(), sierra_pack(), 0.9);
  damaged.lose_motor();
  EXPECT_GT(damaged.step(0, 0, 0.1).power_w, healthy.step(0, 0, 0.1).power_w);
  EXPECT_EQ(damaged.motors_lost(), 1);
}

TEST(PowerPlant, AnEmptyPackIsExhaustedAndStaysSo) {
  PowerPlant plant(small_quad(), sierra_pack(), 0.001);
  for (int i = 0; i < 10000 && !plant.state().exhausted; ++i) plant.step(0, 2, 1.0);
  EXPECT_TRUE(plant.state().exhausted);
  const double soc = plant.state().soc_fraction;
  plant.step(0, 0, 1.0);
  EXPECT_EQ(plant.state().soc_fraction, soc);
  EXPECT_GE(soc, 0.0);
}

}  // namespace
}  // namespace haven::sim
