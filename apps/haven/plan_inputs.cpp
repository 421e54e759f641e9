#include "apps/haven/plan_inputs.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "haven/core/file.hpp"
#include "haven/diagnosis/json.hpp"
#include "haven/fml/load.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/planning/inputs.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/world/load.hpp"

namespace haven::app {

core::Result<planning::Health> read_health(const std::string& text, const std::string& file,
                                           const fml::CompiledModel& model) {
  if (text.find(diagnosis::kDiagnosisFormatTag) != std::string::npos) {
    auto d = diagnosis::diagnosis_from_json(text, model, file);
    if (!d) return std::unexpected(d.error());
    return planning::health_from_diagnosis(*d, model);
  }
  auto h = planning::parse_health(text, file);
  if (!h) return std::unexpected(h.error());
  return planning::resolve_health(*h, model);
}

core::Result<std::unique_ptr<PlanInputs>> load_plan_inputs(
    const std::string& model_path, const std::vector<std::string>& world_paths,
    const std::string& mission, const std::string& state_path, const std::string& health_path,
    const std::string& aircraft_path) {
  auto in = std::make_unique<PlanInputs>();
  if (!model_path.empty()) {
    auto m = fml::load_compiled_model(model_path);
    if (!m) return std::unexpected(m.error());
    in->model = std::move(*m);
  }
  std::vector<std::filesystem::path> sources(world_paths.begin(), world_paths.end());
  std::string plan_name = mission;
  if (!mission.empty() && std::filesystem::is_regular_file(mission)) {
    // A mission file: merged into the world; its (first) flight plan is the mission.
    auto data = io::read_world_file(mission);
    if (!data) return std::unexpected(data.error());
    if (data->plans.empty())
      return core::fail(core::ErrorKind::usage,
                        fmt::format("{}: no flight plan in the mission file", mission));
    plan_name = data->plans.front().name;
    sources.emplace_back(mission);
  }
  auto w = world::load_world(sources);
  if (!w) return std::unexpected(w.error());
  in->world = std::make_unique<world::World>(std::move(*w));
  if (!mission.empty()) {
    in->plan = in->world->find_plan(plan_name);
    if (!in->plan) {
      std::vector<std::string> names;
      for (const auto& p : in->world->plans()) names.push_back(p.name);
      return core::fail(core::ErrorKind::usage,
                        fmt::format("no flight plan '{}' in the world (plans: {})", plan_name,
                                    fmt::join(names, ", ")));
    }
  }
  if (!aircraft_path.empty()) {
    auto a = prognostics::load_aircraft(aircraft_path);
    if (!a) return std::unexpected(a.error());
    in->aircraft = std::make_unique<prognostics::Aircraft>(std::move(*a));
    in->limits = planning::limits_from_aircraft(*in->aircraft);
    in->energy = std::make_unique<planning::PrognosticsEnergy>(*in->aircraft);
  } else {
    // No profile: an S1000-class constant-power model (1.5 kW hover, 6S 16 Ah ≈ 1.28 MJ).
    in->energy = std::make_unique<planning::ConstantPowerEnergy>(1500, 1.28e6, 9.5);
  }
  in->airspace = std::make_unique<planning::WorldAirspace>(*in->world);

  if (!state_path.empty()) {
    auto text = core::read_text_file(state_path);
    if (!text) return std::unexpected(text.error());
    auto sf = planning::parse_state(*text, state_path);
    if (!sf) return std::unexpected(sf.error());
    auto& st = in->state;
    const auto enu = in->world->to_enu(sf->position);
    auto amsl = in->world->to_amsl_m(sf->altitude, sf->position);
    if (!amsl) return std::unexpected(amsl.error());
    st.position = {enu.x(), enu.y(), *amsl};
    st.ground_speed_mps = sf->ground_speed_mps;
    st.t_s = sf->t_s;
    st.soc_fraction = sf->soc_fraction;
    st.soc_sigma = sf->soc_sigma;
    st.mode = sf->mode;
    st.tags_here = sf->tags_here;
    st.recoveries_used = sf->recoveries_used;
    st.procedures_flown = sf->procedures_flown;
    if (!st.mode.empty() && !model_path.empty() && in->model.mode_index(st.mode) == fml::kNone)
      return core::fail(
          core::ErrorKind::usage,
          fmt::format("{}: mode '{}' is not a mode of the model", state_path, st.mode));
    if (in->plan) {
      std::size_t next = sf->next_waypoint_index.value_or(0);
      if (sf->next_waypoint_name) {
        next = in->plan->waypoints.size();
        for (std::size_t i = 0; i < in->plan->waypoints.size(); ++i)
          if (in->plan->waypoints[i].name == *sf->next_waypoint_name) {
            next = i;
            break;
          }
        if (next == in->plan->waypoints.size())
          return core::fail(core::ErrorKind::usage,
                            fmt::format("{}: no waypoint '{}' in plan '{}'", state_path,
                                        *sf->next_waypoint_name, in->plan->name));
      }
      if (next > in->plan->waypoints.size())
        return core::fail(
            core::ErrorKind::usage,
            fmt::format("{}: next_waypoint {} is past the plan's end", state_path, next));
      in->mission = planning::mission_from_plan(*in->plan, next);
    }
  }
  if (!health_path.empty() && !model_path.empty()) {
    auto text = core::read_text_file(health_path);
    if (!text) return std::unexpected(text.error());
    auto h = read_health(*text, health_path, in->model);
    if (!h) return std::unexpected(h.error());
    in->health = std::move(*h);
  }
  return in;
}

}  // namespace haven::app
