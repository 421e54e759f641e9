#pragma once
// The true energy system of the simulated vehicle: the prognostics power model and battery,
// integrated at the simulation step. The sim uses the same physics as the planner's prediction
// on purpose (the prediction's honesty is then a matter of its uncertainty box, which the
// campaigns exercise); what differs is the truth the sim is given — a weak battery, a lost
// motor, the actual wind — which the planner does not know.
//
// Faults: a weak battery scales capacity down and resistance up from its onset; a lost motor
// raises the power needed to hover (the remaining rotors work harder: ×n/(n−1) on the disk
// loading gives ×sqrt(n/(n−1)) on the induced power).
#include <optional>

#include "haven/prognostics/energy.hpp"

namespace haven::sim {

struct BatteryState {
  double soc_fraction = 1.0;
  double voltage_v = 0;
  double current_a = 0;
  double power_w = 0;
  bool exhausted = false;  // no real current solution, or SoC 0: the vehicle falls
};

class PowerPlant {
 public:
  PowerPlant(const prognostics::RotorcraftParams& rotorcraft,
             const prognostics::BatteryParams& battery, double start_soc_fraction);

  // Integrates one step of dt_s at this airspeed and climb rate.
  const BatteryState& step(double airspeed_mps, double climb_mps, double dt_s);

  void weaken_battery(double capacity_factor, double resistance_factor);
  void lose_motor();

  const BatteryState& state() const { return state_; }
  int motors_lost() const { return motors_lost_; }

 private:
  prognostics::PowerModel power_model_;
  prognostics::Battery battery_;
  prognostics::BatteryFactors factors_{};
  int rotor_count_;
  int motors_lost_ = 0;
  BatteryState state_;
};

}  // namespace haven::sim
