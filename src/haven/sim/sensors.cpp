#include "haven/sim/sensors.hpp"

#include <cmath>
#include <limits>

namespace haven::sim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

std::optional<Sensor> sensor_from_name(const std::string& name) {
  if (name == "baro") return Sensor::baro;
  if (name == "gps") return Sensor::gps;
  if (name == "lidar") return Sensor::lidar;
  if (name == "imu") return Sensor::imu;
  return std::nullopt;
}

std::optional<SensorFaultKind> sensor_fault_from_name(const std::string& name) {
  if (name == "stuck") return SensorFaultKind::stuck;
  if (name == "bias") return SensorFaultKind::bias;
  if (name == "drift") return SensorFaultKind::drift;
  if (name == "dropout") return SensorFaultKind::dropout;
  if (name == "noise") return SensorFaultKind::noise;
  return std::nullopt;
}

const char* to_string(Sensor sensor) {
  switch (sensor) {
    case Sensor::baro: return "baro";
    case Sensor::gps: return "gps";
    case Sensor::lidar: return "lidar";
    case Sensor::imu: return "imu";
  }
  return "?";
}

const char* to_string(SensorFaultKind kind) {
  switch (kind) {
    case SensorFaultKind::stuck: return "stuck";
    case SensorFaultKind::bias: return "bias";
    case SensorFaultKind::drift: return "drift";
    case SensorFaultKind::dropout: return "dropout";
    case SensorFaultKind::noise: return "noise";
  }
  return "?";
}

SensorSuite::SensorSuite(SensorNoise noise, std::vector<SensorFault> faults, std::uint64_t seed)
    : noise_(noise),
      faults_(std::move(faults)),
      baro_rng_(Rng(seed).fork(1)),
      gps_rng_(Rng(seed).fork(2)),
      lidar_rng_(Rng(seed).fork(3)),
      imu_rng_(Rng(seed).fork(4)) {}

double SensorSuite::apply_faults(Sensor sensor, double t_s, double healthy, double& last_healthy,
                                 Rng& rng) const {
  double value = healthy;
  bool stuck = false;
  std::optional<double> frozen;
  for (const auto& f : faults_) {
    if (f.sensor != sensor || t_s < f.start_s) continue;
    switch (f.kind) {
      case SensorFaultKind::stuck:
        stuck = true;
        if (f.stuck_value) frozen = f.stuck_value;
        break;
      case SensorFaultKind::bias: value += f.magnitude; break;
      case SensorFaultKind::drift: value += f.rate_per_s * (t_s - f.start_s); break;
      case SensorFaultKind::dropout: return kNaN;
      case SensorFaultKind::noise: value += rng.normal(0, f.magnitude); break;
    }
  }
  if (stuck) return frozen ? *frozen : last_healthy;
  last_healthy = value;
  return value;
}

SensorReadings SensorSuite::read(const VehicleState& truth, double ground_up_m,
                                 double accel_up_mps2) {
  SensorReadings r;
  r.t_s = truth.t_s;
  const double up = truth.position.up_m;
  // Draw every noise sample every step, faulty or not, so that injecting a fault into one sensor
  // does not shift the random stream of the others (counterfactual runs stay comparable).
  const double baro_noise = baro_rng_.normal(0, noise_.baro_sigma_m);
  const double gps_noise = gps_rng_.normal(0, noise_.gps_sigma_m);
  const double gps_e = gps_rng_.normal(0, noise_.gps_sigma_m);
  const double gps_n = gps_rng_.normal(0, noise_.gps_sigma_m);
  const double lidar_noise = lidar_rng_.normal(0, noise_.lidar_sigma_m);
  const double imu_noise = imu_rng_.normal(0, noise_.imu_sigma_mps2);

  r.alt_baro_m = apply_faults(Sensor::baro, truth.t_s, up + baro_noise, last_baro_, baro_rng_);
  r.alt_gps_m = apply_faults(Sensor::gps, truth.t_s, up + gps_noise, last_gps_, gps_rng_);
  const double agl = up - ground_up_m;
  const double lidar_true =
      agl <= noise_.lidar_max_range_m ? std::max(0.0, agl + lidar_noise) : kNaN;
  r.alt_lidar_m = apply_faults(Sensor::lidar, truth.t_s, lidar_true, last_lidar_, lidar_rng_);
  r.accel_up_mps2 =
      apply_faults(Sensor::imu, truth.t_s, accel_up_mps2 + imu_noise, last_imu_, imu_rng_);
  r.east_m = truth.position.east_m + gps_e;
  r.north_m = truth.position.north_m + gps_n;
  return r;
}

}  // namespace haven::sim
