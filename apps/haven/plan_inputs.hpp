#pragma once
// What `haven plan` and `haven validate` read: model, world, mission, STATE, HEALTH, aircraft,
// resolved into the planner's values. Owned by the planning engineer (used by plan_command.cpp
// and validate_command.cpp only).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/planning/environment.hpp"
#include "haven/planning/types.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/world/world.hpp"

namespace haven::app {

struct PlanInputs {
  fml::CompiledModel model;
  std::unique_ptr<world::World> world;
  const world::FlightPlan* plan = nullptr;
  planning::Mission mission;
  planning::State state;
  planning::Health health;
  std::unique_ptr<prognostics::Aircraft> aircraft;
  planning::AircraftLimits limits;
  std::unique_ptr<planning::Airspace> airspace;
  std::unique_ptr<planning::EnergyModel> energy;
};

// Empty strings skip an input (validate needs no mission); `model` empty: no model (health is
// then ignored).
core::Result<std::unique_ptr<PlanInputs>> load_plan_inputs(
    const std::string& model, const std::vector<std::string>& world, const std::string& mission,
    const std::string& state, const std::string& health, const std::string& aircraft);

// HEALTH text: the hand-written form or `haven diagnose --json` output (by its format tag).
core::Result<planning::Health> read_health(const std::string& text, const std::string& file,
                                           const fml::CompiledModel& model);

}  // namespace haven::app
