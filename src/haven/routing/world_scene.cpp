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

Scene keep_outs_from_world(const world::World& world, double alt_amsl_m, double t_s,
                           const WorldSceneOptions& options) {
  Scene scene;
  const double until_s = std::max(t_s, options.until_s);
  std::vector<Polygon> inclusions;
  const bool fence_inclusion = options.inclusion == InclusionSource::fences ||
                               options.inclusion == InclusionSource::fences_and_own_volumes;
  const bool own_inclusion = options.inclusion == InclusionSource::own_volumes ||
                             options.inclusion == InclusionSource::fences_and_own_volumes;
  for (const world::AirspaceVolume& v : world.volumes()) {
    if (!band_contains(v.band, alt_amsl_m) || !v.window.overlaps(t_s, until_s)) continue;
    if (v.kind == world::VolumeKind::own_operating) {
      if (own_inclusion) inclusions.push_back(v.footprint.enu_polygon);
      continue;
    }
    scene.keep_outs.push_back({v.id, v.footprint.enu_polygon});
  }
  for (const world::Geofence& f : world.fences()) {
    if (!band_contains(f.band, alt_amsl_m)) continue;
    if (f.inclusion) {
      if (fence_inclusion) inclusions.push_back(f.footprint.enu_polygon);
      continue;
    }
    if (!f.requires_function.empty() && options.available_functions.contains(f.requires_function))
      continue;
    scene.keep_outs.push_back({f.id, f.footprint.enu_polygon});
  }
  if (options.obstacles)
    for (const world::Obstacle& o : world.obstacles())
      if (o.top_amsl_m >= alt_amsl_m) scene.keep_outs.push_back({o.id, o.footprint.enu_polygon});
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
