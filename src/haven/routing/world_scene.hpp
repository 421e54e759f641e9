#pragma once
// From the world to the router's plain input: the keep-outs that matter at one altitude and time
// (decision.md "Routes for DA"): volumes reserved for others and no-fly volumes active at t_s (or
// at any time up to `until_s`) whose altitude band contains the altitude, exclusion geofences
// whose band contains it (unless their `requires_function` is available), obstacles whose top is
// at or above it. The inclusion area, when asked, is the inclusion fences and/or the own operating
// volumes that apply there, intersected (the largest part is kept when that splits them).
#include <set>
#include <string>

#include "haven/routing/router.hpp"
#include "haven/world/world.hpp"

namespace haven::routing {

enum class InclusionSource { none, fences, own_volumes, fences_and_own_volumes };

struct WorldSceneOptions {
  std::set<std::string> available_functions;  // e.g. {"precision_altitude"}
  bool obstacles = true;
  InclusionSource inclusion = InclusionSource::fences;
  double until_s = -world::kInf;  // > t_s: also volumes that become active before until_s
};

Scene keep_outs_from_world(const world::World& world, double alt_amsl_m, double t_s,
                           const WorldSceneOptions& options = {});

}  // namespace haven::routing
