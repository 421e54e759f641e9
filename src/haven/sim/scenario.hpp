#pragma once
// A simulation scenario (docs/formats/scenario.md): which model, monitor spec, world, mission
// and aircraft to fly, where the flight starts, the simulation settings, the faults injected into
// the truth, and the messages the ground station and UTM send during the flight. Paths are
// relative to the scenario file. The reader reports every problem with file, line and column.
//
// The sim only holds the scenario as values: which stage reads which file is the caller's.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/sim/sensors.hpp"
#include "haven/sim/vehicle.hpp"

namespace haven::sim {

enum class TruthFaultKind { sensor, battery_weak, motor_loss };

struct TruthFault {
  TruthFaultKind kind = TruthFaultKind::sensor;
  double at_s = 0;
  SensorFault sensor;              // kind == sensor (its start_s = at_s)
  double capacity_factor = 1.0;    // battery_weak
  double resistance_factor = 1.0;  // battery_weak
  core::SourceLocation source;
};

enum class GroundMessageKind { reserve_volumes, close_site, new_mission };

struct GroundMessage {
  GroundMessageKind kind = GroundMessageKind::reserve_volumes;
  double at_s = 0;
  std::filesystem::path file;  // reserve_volumes: world source with the volumes (F3548, GeoJSON);
                               // new_mission: a world source with a flight plan
  std::string site;            // close_site
  std::string mission;         // new_mission: plan name in that file ("" = its first)
  core::SourceLocation source;
};

struct Scenario {
  std::string name;
  std::filesystem::path file;  // the scenario itself
  std::filesystem::path model;
  std::filesystem::path monitors;
  std::vector<std::filesystem::path> world;
  std::string mission;  // flight plan name in the world ("" = the first)
  std::filesystem::path aircraft;

  std::size_t start_waypoint = 0;  // the flight starts hovering at this waypoint of the mission
  double start_soc_fraction = 1.0;

  double dt_s = 0.1;
  double duration_s = 1200;
  std::uint64_t seed = 1;
  Wind wind;
  SensorNoise noise;
  std::string search = "first";  // first | best
  std::size_t search_max_nodes = 200000;

  std::vector<TruthFault> faults;       // sorted by time
  std::vector<GroundMessage> messages;  // sorted by time
};

core::Result<Scenario> parse_scenario(std::string_view text, const std::filesystem::path& file);
core::Result<Scenario> load_scenario(const std::filesystem::path& file);

}  // namespace haven::sim
