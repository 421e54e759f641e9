#include "haven/routing/world_scene.hpp"

#include <algorithm>
#include <cmath>

#include <boost/geometry/geometries/multi_polygon.hpp>

namespace haven::routing {

namespace {
bool band_contains(const world::AltitudeBand& band, double alt_amsl_m) {
  return alt_amsl_m >= band.lower_amsl_m && alt_amsl_m <= band.upper_amsl_m;
}
}  // namespace

std::vector<KeepOutRef> keep_out_refs(const world::World& world, double alt_amsl_m, double t_s,
                                      const WorldSceneOptions& options) {
  std::vector<KeepOutRef> out;
  const double until_s = std::max(t_s, options.until_s);
  for (std::size_t i = 0; i < world.volumes().size(); ++i) {
    const world::AirspaceVolume& v = world.volumes()[i];
    if (v.kind == world::VolumeKind::own_operating || !band_contains(v.band, alt_amsl_m) ||
        !v.window.overlaps(t_s, until_s))
      continue;
    out.push_back({KeepOutRef::Kind::volume, static_cast<std::uint32_t>(i)});
  }
  for (std::size_t i = 0; i < world.fences().size(); ++i) {
    const world::Geofence& f = world.fences()[i];
    if (f.inclusion || !band_contains(f.band, alt_amsl_m)) continue;
    if (!f.requires_function.empty() && options.available_functions.contains(f.requires_function))
      continue;
    out.push_back({KeepOutRef::Kind::fence, static_cast<std::uint32_t>(i)});
  }
  if (options.obstacles)
    for (std::size_t i = 0; i < world.obstacles().size(); ++i)
      if (world.obstacles()[i].top_amsl_m >= alt_amsl_m)
        out.push_back({KeepOutRef::Kind::obstacle, static_cast<std::uint32_t>(i)});
  return out;
}

Scene keep_outs_from_world(const world::World& world, double alt_amsl_m, double t_s,
                           const WorldSceneOptions& options) {
  Scene scene;
  // Volumes, fences and obstacles all have an id and a footprint.
  auto add = [&](const auto& item) {
    scene.keep_outs.push_back({item.id, item.footprint.enu_polygon});
  };
  for (const KeepOutRef& r : keep_out_refs(world, alt_amsl_m, t_s, options)) {
    switch (r.kind) {
      case KeepOutRef::Kind::volume: add(world.volumes()[r.index]); break;
      case KeepOutRef::Kind::fence: add(world.fences()[r.index]); break;
      case KeepOutRef::Kind::obstacle: add(world.obstacles()[r.index]); break;
    }
  }
  const double until_s = std::max(t_s, options.until_s);
  std::vector<Polygon> inclusions;
  const bool fence_inclusion = options.inclusion == InclusionSource::fences ||
                               options.inclusion == InclusionSource::fences_and_own_volumes;
  const bool own_inclusion = options.inclusion == InclusionSource::own_volumes ||
                             options.inclusion == InclusionSource::fences_and_own_volumes;
  if (own_inclusion)
    for (const world::AirspaceVolume& v : world.volumes())
      if (v.kind == world::VolumeKind::own_operating && band_contains(v.band, alt_amsl_m) &&
          v.window.overlaps(t_s, until_s))
        inclusions.push_back(v.footprint.enu_polygon);
  if (fence_inclusion)
    for (const world::Geofence& f : world.fences())
      if (f.inclusion && band_contains(f.band, alt_amsl_m))
        inclusions.push_back(f.footprint.enu_polygon);
  if (!inclusions.empty()) {
    bg::model::multi_polygon<Polygon> area;
    area.push_back(inclusions.front());
    for (std::size_t i = 1; i < inclusions.size(); ++i) {
      bg::model::multi_polygon<Polygon> next;
      bg::intersection(area, inclusions[i], next);
      area = std::move(next);
    }
    if (area.empty()) {
      scene.inclusion = Polygon{};  // nothing is inside: every goal is outside
    } else {
      const auto largest =
          std::max_element(area.begin(), area.end(), [](const auto& a, const auto& b) {
            return std::abs(bg::area(a)) < std::abs(bg::area(b));
          });
      scene.inclusion = *largest;
    }
    scene.inclusion_id = "inclusion";
  }
  return scene;
}

}  // namespace haven::routing
