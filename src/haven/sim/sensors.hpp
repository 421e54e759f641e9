#pragma once
// The sensors of the S1000-class vehicle, read from the true state with noise, and the faults
// that can be injected into each. A reading that is not available (dropout, LIDAR out of range)
// is NaN — the monitors turn NaN into ERROR and so into UNKNOWN test results.
//
// Fault semantics, from `start_s` on:
//   stuck   the reading freezes at its last healthy value (or at `stuck_value`, e.g. the
//           return off a bush it took just before it froze)
//   bias    + magnitude
//   drift   + rate_per_s · (t − start_s)
//   dropout NaN
//   noise   extra Gaussian noise of sigma = magnitude
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "haven/sim/random.hpp"
#include "haven/sim/vehicle.hpp"

namespace haven::sim {

enum class Sensor { baro, gps, lidar, imu };
enum class SensorFaultKind { stuck, bias, drift, dropout, noise };

std::optional<Sensor> sensor_from_name(const std::string& name);
std::optional<SensorFaultKind> sensor_fault_from_name(const std::string& name);
const char* to_string(Sensor sensor);
const char* to_string(SensorFaultKind kind);

struct SensorFault {
  Sensor sensor = Sensor::lidar;
  SensorFaultKind kind = SensorFaultKind::stuck;
  double start_s = 0;
  double magnitude = 0;               // m (bias), m (noise sigma)
  double rate_per_s = 0;              // m/s (drift)
  std::optional<double> stuck_value;  // stuck: the frozen reading; default the last healthy one
};

struct SensorNoise {
  double baro_sigma_m = 0.15;
  double gps_sigma_m = 0.5;
  double lidar_sigma_m = 0.03;
  double imu_sigma_mps2 = 0.05;
  double lidar_max_range_m = 40;
};

struct SensorReadings {
  double t_s = 0;
  double alt_baro_m = 0;     // height above home, barometric
  double alt_gps_m = 0;      // height above home, GPS
  double alt_lidar_m = 0;    // height above the ground below (AGL), NaN out of range
  double accel_up_mps2 = 0;  // IMU vertical acceleration (gravity removed)
  double east_m = 0;         // GPS position, ENU from home
  double north_m = 0;
};

class SensorSuite {
 public:
  SensorSuite(SensorNoise noise, std::vector<SensorFault> faults, std::uint64_t seed);

  // `ground_up_m` is the terrain height above home under the vehicle; `accel_up_mps2` the true
  // vertical acceleration over the last step.
  SensorReadings read(const VehicleState& truth, double ground_up_m, double accel_up_mps2);

  // Adds a fault at run time (the scenario's injections arrive this way too).
  void inject(const SensorFault& fault) { faults_.push_back(fault); }
  const std::vector<SensorFault>& faults() const { return faults_; }

 private:
  double apply_faults(Sensor sensor, double t_s, double healthy, double& last_healthy,
                      Rng& rng) const;

  SensorNoise noise_;
  std::vector<SensorFault> faults_;
  Rng baro_rng_, gps_rng_, lidar_rng_, imu_rng_;
  double last_baro_ = 0, last_gps_ = 0, last_lidar_ = 0, last_imu_ = 0;
};

}  // namespace haven::sim
