#include "haven/sim/vehicle.hpp"

#include <algorithm>

namespace haven::sim {

namespace {
// Moves `value` toward `target` by at most `max_change`.
double approach(double value, double target, double max_change) {
  return value + std::clamp(target - value, -max_change, max_change);
}
}  // namespace

Multirotor::Multirotor(VehicleLimits limits, VehicleState initial)
    : limits_(limits), state_(initial) {}

void Multirotor::step(const VelocityCommand& command, double dt_s, double ground_up_m) {
  state_.t_s += dt_s;
  if (state_.landed || state_.parachute_deployed) {
    state_.velocity = {};
    if (state_.parachute_deployed && !state_.landed) {
      // Under canopy: ~5 m/s descent, drifting with nothing we model.
      state_.position.up_m = std::max(ground_up_m, state_.position.up_m - 5.0 * dt_s);
      state_.landed = state_.position.up_m <= ground_up_m + 1e-9;
    }
    return;
  }
  // Horizontal: clamp the commanded speed, then limit the change of the velocity vector.
  double ce = command.east_mps, cn = command.north_mps;
  const double commanded_speed = std::hypot(ce, cn);
  if (commanded_speed > limits_.max_speed_mps && commanded_speed > 0) {
    ce *= limits_.max_speed_mps / commanded_speed;
    cn *= limits_.max_speed_mps / commanded_speed;
  }
  const double de = ce - state_.velocity.east_m, dn = cn - state_.velocity.north_m;
  const double dv = std::hypot(de, dn), dv_max = limits_.max_accel_mps2 * dt_s;
  const double scale = dv > dv_max ? dv_max / dv : 1.0;
  state_.velocity.east_m += de * scale;
  state_.velocity.north_m += dn * scale;

  const double cu = std::clamp(command.up_mps, -limits_.max_descent_mps, limits_.max_climb_mps);
  state_.velocity.up_m = approach(state_.velocity.up_m, cu, limits_.max_vertical_accel_mps2 * dt_s);

  state_.position.east_m += state_.velocity.east_m * dt_s;
  state_.position.north_m += state_.velocity.north_m * dt_s;
  state_.position.up_m += state_.velocity.up_m * dt_s;
  if (state_.position.up_m <= ground_up_m) {
    state_.position.up_m = ground_up_m;
    state_.velocity = {};
    state_.landed = true;
  }
}

void Multirotor::degrade(double factor) {
  factor = std::clamp(factor, 0.05, 1.0);
  limits_.max_climb_mps *= factor;
  limits_.max_speed_mps *= factor;
}

void Multirotor::deploy_parachute() { state_.parachute_deployed = true; }

double Multirotor::airspeed_mps(const Wind& wind) const {
  return std::hypot(state_.velocity.east_m - wind.east_mps,
                    state_.velocity.north_m - wind.north_mps);
}

double horizontal_distance_m(const core::Enu& a, const core::Enu& b) {
  return std::hypot(b.east_m - a.east_m, b.north_m - a.north_m);
}

VelocityCommand velocity_toward(const core::Enu& from, const core::Enu& target, double speed_mps,
                                double climb_mps, const VehicleLimits& limits) {
  VelocityCommand c;
  const double de = target.east_m - from.east_m, dn = target.north_m - from.north_m;
  const double d = std::hypot(de, dn);
  if (d > 1e-6) {
    // v² = 2·a·d: the fastest speed from which the vehicle can still stop at the target.
    const double v =
        std::min({speed_mps, limits.max_speed_mps, std::sqrt(2.0 * limits.max_accel_mps2 * d)});
    c.east_mps = de / d * v;
    c.north_mps = dn / d * v;
  }
  const double du = target.up_m - from.up_m;
  const double rate = du >= 0 ? std::min(climb_mps, limits.max_climb_mps) : limits.max_descent_mps;
  const double v_up =
      std::min(rate, std::sqrt(2.0 * limits.max_vertical_accel_mps2 * std::abs(du)));
  c.up_mps = du >= 0 ? v_up : -v_up;
  return c;
}

}  // namespace haven::sim
