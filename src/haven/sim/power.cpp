#include "haven/sim/power.hpp"

#include <algorithm>
#include <cmath>

namespace haven::sim {

PowerPlant::PowerPlant(const prognostics::RotorcraftParams& rotorcraft,
                       const prognostics::BatteryParams& battery, double start_soc_fraction)
    : power_model_(rotorcraft), battery_(battery), rotor_count_(rotorcraft.rotor_count) {
  state_.soc_fraction = std::clamp(start_soc_fraction, 0.0, 1.0);
  state_.voltage_v = battery_.ocv_v(state_.soc_fraction);
}

const BatteryState& PowerPlant::step(double airspeed_mps, double climb_mps, double dt_s) {
  if (state_.exhausted) return state_;
  prognostics::PowerFactors power_factors;
  if (motors_lost_ > 0 && rotor_count_ > motors_lost_) {
    power_factors.hover_factor =
        std::sqrt(static_cast<double>(rotor_count_) / (rotor_count_ - motors_lost_));
  }
  const double power_w = power_model_.power_w(airspeed_mps, climb_mps, power_factors);
  const auto current = battery_.current_a(state_.soc_fraction, power_w, factors_);
  state_.power_w = power_w;
  if (!current) {
    state_.exhausted = true;
    state_.current_a = 0;
    return state_;
  }
  state_.current_a = *current;
  state_.soc_fraction = std::max(
      0.0, state_.soc_fraction + battery_.soc_rate_per_s(power_w, *current, factors_) * dt_s);
  state_.voltage_v = battery_.loaded_voltage_v(state_.soc_fraction, *current, factors_);
  if (state_.soc_fraction <= 0.0) state_.exhausted = true;
  return state_;
}

void PowerPlant::weaken_battery(double capacity_factor, double resistance_factor) {
  factors_.capacity_factor *= capacity_factor;
  factors_.resistance_factor *= resistance_factor;
}

void PowerPlant::lose_motor() {
  if (motors_lost_ + 1 < rotor_count_) ++motors_lost_;
}

}  // namespace haven::sim
