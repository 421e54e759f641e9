#pragma once
// Multirotor kinematics under velocity commands, in the local ENU frame of the world's home
// (metres; up = height above home). The autopilot is assumed to hold its track against wind, so
// wind changes only the airspeed (which the power model needs), not the ground track.
// Accelerations are limited per axis group (horizontal, vertical); speeds and rates are clamped
// to the limits in force, which a motor loss lowers.
#include <cmath>

#include "haven/core/geodesy.hpp"

namespace haven::sim {

struct VehicleLimits {
  double max_speed_mps = 15;  // horizontal ground speed
  double max_climb_mps = 5;
  double max_descent_mps = 3;
  double max_accel_mps2 = 3;  // horizontal
  double max_vertical_accel_mps2 = 2;
};

struct VehicleState {
  double t_s = 0;
  core::Enu position;  // m, ENU from home; up_m = height above home
  core::Enu velocity;  // m/s, ENU
  bool landed = false;
  bool parachute_deployed = false;
};

struct VelocityCommand {
  double east_mps = 0;
  double north_mps = 0;
  double up_mps = 0;
};

struct Wind {
  double east_mps = 0;
  double north_mps = 0;
};

class Multirotor {
 public:
  Multirotor(VehicleLimits limits, VehicleState initial);

  // Advances by dt_s toward the commanded velocity within the limits. A landed or parachuted
  // vehicle does not move. Ground contact (`ground_up_m`, terrain height above home under the
  // vehicle) stops a descent and sets `landed` when the vehicle touches it slowly.
  void step(const VelocityCommand& command, double dt_s, double ground_up_m);

  // A motor lost: climb and horizontal limits scale by `factor` (0..1].
  void degrade(double factor);
  void deploy_parachute();

  const VehicleState& state() const { return state_; }
  const VehicleLimits& limits() const { return limits_; }
  double ground_speed_mps() const {
    return std::hypot(state_.velocity.east_m, state_.velocity.north_m);
  }
  double airspeed_mps(const Wind& wind) const;

 private:
  VehicleLimits limits_;
  VehicleState state_;
};

// The velocity that flies from `from` straight toward `target` at `speed_mps`, slowing down so
// that it can stop at the target within the acceleration limit (no overshoot).
VelocityCommand velocity_toward(const core::Enu& from, const core::Enu& target, double speed_mps,
                                double climb_mps, const VehicleLimits& limits);

double horizontal_distance_m(const core::Enu& a, const core::Enu& b);

}  // namespace haven::sim
