#include "haven/sim/sensors.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace haven::sim {
namespace {

SensorNoise quiet() {
  SensorNoise n;
  n.baro_sigma_m = n.gps_sigma_m = n.lidar_sigma_m = n.imu_sigma_mps2 = 0;
  return n;
}

VehicleState at(double t_s, double up_m) {
  VehicleState s;
  s.t_s = t_s;
  s.position.up_m = up_m;
  return s;
}

TEST(SensorSuite, HealthySensorsReadTheTruth) {
  SensorSuite suite(quiet(), {}, 1);
  const auto r = suite.read(at(1, 10), 2, 0);
  EXPECT_DOUBLE_EQ(r.alt_baro_m, 10);
  EXPECT_DOUBLE_EQ(r.alt_gps_m, 10);
  EXPECT_DOUBLE_EQ(r.alt_lidar_m, 8);  // above the ground below, not above home
}

TEST(SensorSuite, StuckLidarFreezesAtItsLastHealthyValueWhileTheOthersFollowAClimb) {
  SensorSuite suite(quiet(), {{Sensor::lidar, SensorFaultKind::stuck, 120, 0, 0, std::nullopt}}, 1);
  suite.read(at(119, 4), 0, 0);
  const auto during = suite.read(at(125, 8), 0, 0);
  EXPECT_DOUBLE_EQ(during.alt_lidar_m, 4);
  EXPECT_DOUBLE_EQ(during.alt_baro_m, 8);
  EXPECT_DOUBLE_EQ(during.alt_gps_m, 8);
}

TEST(SensorSuite, StuckAtAGivenValueReadsItWhateverTheTruth) {
  SensorFault f{Sensor::lidar, SensorFaultKind::stuck, 10, 0, 0, std::nullopt};
  f.stuck_value = 2.05;
  SensorSuite suite(quiet(), {f}, 1);
  EXPECT_DOUBLE_EQ(suite.read(at(5, 4), 0, 0).alt_lidar_m, 4);
  EXPECT_DOUBLE_EQ(suite.read(at(11, 4), 0, 0).alt_lidar_m, 2.05);
  EXPECT_DOUBLE_EQ(suite.read(at(12, 8), 0, 0).alt_lidar_m, 2.05);
}

TEST(SensorSuite, BiasDriftAndDropoutApplyFromTheirStart) {
  SensorSuite suite(quiet(),
                    {{Sensor::baro, SensorFaultKind::bias, 10, 3, 0, std::nullopt},
                     {Sensor::gps, SensorFaultKind::drift, 10, 0, 0.5, std::nullopt},
                     {Sensor::lidar, SensorFaultKind::dropout, 20, 0, 0, std::nullopt}},
                    1);
  const auto before = suite.read(at(5, 4), 0, 0);
  EXPECT_DOUBLE_EQ(before.alt_baro_m, 4);
  const auto after = suite.read(at(14, 4), 0, 0);
  EXPECT_DOUBLE_EQ(after.alt_baro_m, 7);
  EXPECT_DOUBLE_EQ(after.alt_gps_m, 6);
  EXPECT_FALSE(std::isnan(after.alt_lidar_m));
  EXPECT_TRUE(std::isnan(suite.read(at(21, 4), 0, 0).alt_lidar_m));
}

TEST(SensorSuite, LidarOutOfRangeReadsNaN) {
  SensorSuite suite(quiet(), {}, 1);
  EXPECT_TRUE(std::isnan(suite.read(at(1, 100), 0, 0).alt_lidar_m));
}

// A fault in one sensor must not change what the others read: every sensor draws its own noise.
TEST(SensorSuite, AFaultInOneSensorLeavesTheOthersNoiseUnchanged) {
  SensorSuite healthy(SensorNoise{}, {}, 99);
  SensorSuite faulty(SensorNoise{},
                     {{Sensor::lidar, SensorFaultKind::noise, 0, 2.0, 0, std::nullopt}}, 99);
  for (int i = 0; i < 50; ++i) {
    const auto a = healthy.read(at(i, 4), 0, 0);
    const auto b = faulty.read(at(i, 4), 0, 0);
    EXPECT_DOUBLE_EQ(a.alt_baro_m, b.alt_baro_m);
    EXPECT_DOUBLE_EQ(a.alt_gps_m, b.alt_gps_m);
  }
}

TEST(SensorNames, RoundTrip) {
  for (auto s : {Sensor::baro, Sensor::gps, Sensor::lidar, Sensor::imu})
    EXPECT_EQ(sensor_from_name(to_string(s)), s);
  for (auto k : {SensorFaultKind::stuck, SensorFaultKind::bias, SensorFaultKind::drift,
                 SensorFaultKind::dropout, SensorFaultKind::noise})
    EXPECT_EQ(sensor_fault_from_name(to_string(k)), k);
  EXPECT_FALSE(sensor_from_name("sonar"));
}

}  // namespace
}  // namespace haven::sim
