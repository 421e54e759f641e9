#include "haven/sim/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::sim {
namespace {

using ::testing::HasSubstr;

constexpr const char* kGood = R"(scenario: 1
name: lidar stuck
model: model.fml.yaml
monitors: monitors.c2po
world: [world/field.geojson, mission.plan]
aircraft: aircraft.yaml
start: {waypoint: 1, soc: 0.9}
sim: {dt_s: 0.1, duration_s: 600, seed: 7, wind: {east_mps: 2}}
search: {mode: best}
faults:
  - {at_s: 300, kind: battery_weak, capacity_factor: 0.5}
  - {at_s: 120, sensor: lidar, kind: stuck}
messages:
  - {at_s: 200, kind: close_site, site: pad_south}
)";

TEST(Scenario, ReadsEverySectionWithPathsRelativeToTheFile) {
  auto s = parse_scenario(kGood, "/data/s1000/scenario.yaml");
  ASSERT_TRUE(s) << s.error().details.format_all();
  EXPECT_EQ(s->name, "lidar stuck");
  EXPECT_EQ(s->model, "/data/s1000/model.fml.yaml");
  ASSERT_EQ(s->world.size(), 2u);
  EXPECT_EQ(s->world[1], "/data/s1000/mission.plan");
  EXPECT_EQ(s->start_waypoint, 1u);
  EXPECT_DOUBLE_EQ(s->start_soc_fraction, 0.9);
  EXPECT_EQ(s->seed, 7u);
  EXPECT_DOUBLE_EQ(s->wind.east_mps, 2);
  EXPECT_EQ(s->search, "best");
  ASSERT_EQ(s->faults.size(), 2u);
  // Sorted by time: the LIDAR first.
  EXPECT_EQ(s->faults[0].kind, TruthFaultKind::sensor);
  EXPECT_EQ(s->faults[0].sensor.sensor, Sensor::lidar);
  EXPECT_EQ(s->faults[0].sensor.kind, SensorFaultKind::stuck);
  EXPECT_DOUBLE_EQ(s->faults[0].sensor.start_s, 120);
  EXPECT_EQ(s->faults[1].kind, TruthFaultKind::battery_weak);
  ASSERT_EQ(s->messages.size(), 1u);
  EXPECT_EQ(s->messages[0].site, "pad_south");
}

TEST(Scenario, ReportsEveryProblemWithItsPosition) {
  const char* bad = R"(scenario: 1
model: m.yaml
monitor: x.c2po
world: w.geojson
aircraft: a.yaml
sim: {dt_s: 5}
faults:
  - {at_s: 10, sensor: lidr, kind: stuck}
  - {at_s: 20, kind: stuk, sensor: lidar}
)";
  auto s = parse_scenario(bad, "s.yaml");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, core::ErrorKind::parse);
  const auto all = s.error().details.format_all();
  EXPECT_THAT(
      all,
      HasSubstr(
          "s.yaml:3:1: error: unknown key 'monitor' in a scenario (did you mean 'monitors'?)"));
  EXPECT_THAT(all, HasSubstr("missing required key 'monitors'"));
  EXPECT_THAT(all, HasSubstr("s.yaml:6:13: error: 'dt_s': 5 is outside [0.01, 1]"));
  EXPECT_THAT(all, HasSubstr("s.yaml:8:24: error: unknown sensor 'lidr' (did you mean 'lidar'?)"));
  EXPECT_THAT(all,
              HasSubstr("s.yaml:9:22: error: unknown fault kind 'stuk' (did you mean 'stuck'?)"));
}

TEST(Scenario, SyntaxErrorsAreLocated) {
  auto s = parse_scenario("scenario: 1\nmodel: [unclosed\n", "s.yaml");
  ASSERT_FALSE(s);
  EXPECT_THAT(s.error().details.format_all(), HasSubstr("s.yaml:3:1"));
}

TEST(Scenario, NotAMappingIsRefused) {
  EXPECT_FALSE(parse_scenario("- a\n- b\n", "s.yaml"));
  EXPECT_FALSE(parse_scenario("", "s.yaml"));
}

}  // namespace
}  // namespace haven::sim
