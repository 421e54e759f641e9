#pragma once
// From the world to the router's plain input: the keep-outs that matter at one altitude and time
// (decision.md "Routes for DA"): volumes reserved for others and no-fly volumes active at t_s (or
// at any time up to `until_s`) whose altitude band contains the altitude, exclusion geofences
// whose band contains it (unless their `requires_function` is available), obstacles whose top is
// at or above it. The inclusion area, when asked, is the inclusion fences and/or the own operating
// volumes that apply there, intersected (the largest part is kept when that splits them).
#include <compare>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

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

// Which keep-outs keep_outs_from_world takes, in its order, without copying an outline: for a
// caller that keeps routers by the keep-outs they were built for and asks for one per query.
struct KeepOutRef {
  enum class Kind : std::uint8_t { volume, fence, obstacle };
  Kind kind = Kind::volume;
  std::uint32_t index = 0;  // into world.volumes(), fences() or obstacles()
  friend auto operator<=>(const KeepOutRef&, const KeepOutRef&) = default;
};
std::vector<KeepOutRef> keep_out_refs(const world::World& world, double alt_amsl_m, double t_s,
                                      const WorldSceneOptions& options = {});

}  // namespace haven::routing
