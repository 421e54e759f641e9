#pragma once
// Readers of the planner's STATE and HEALTH inputs (docs/formats/state.md, health.md). They
// parse text (the CLI reads the files); every problem is a located diagnostic, all at once.
// HEALTH accepts the hand-written form and the JSON output of `haven diagnose`.
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/core/geodesy.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/planning/types.hpp"

namespace haven::planning {

struct StateFile {
  core::LatLon position;
  core::Altitude altitude;  // any reference; AGL resolved against the terrain
  double ground_speed_mps = 0;
  double t_s = 0;
  double soc_fraction = 1;
  double soc_sigma = 0;
  std::string mode;
  std::string plan;  // flight plan name in the world ("" = the first)
  std::optional<std::string> next_waypoint_name;
  std::optional<std::size_t> next_waypoint_index;
  std::vector<std::string> tags_here;
  std::vector<std::string> recoveries_used;
  std::map<std::string, std::uint32_t> procedures_flown;
};

core::Result<StateFile> parse_state(std::string_view text, std::string_view file);

// Health by fault id, before it is matched with a model.
struct HealthFile {
  std::map<std::string, FaultLabel> labels;  // fault id → label
  struct Group {
    std::vector<std::string> faults;
    std::vector<std::string> procedures;  // best first
  };
  std::vector<Group> groups;
  std::string file;
};

core::Result<HealthFile> parse_health(std::string_view text, std::string_view file);

// Matches ids with the model (unknown ids are errors with a did-you-mean hint). Faults not
// named are UNKNOWN.
core::Result<Health> resolve_health(const HealthFile& health, const fml::CompiledModel& model);

}  // namespace haven::planning
