#include "haven/routing/world_scene.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "haven/core/geodesy.hpp"

namespace haven::routing {
namespace {

constexpr core::LatLon kOrigin{37.4150, -122.0500};

world::Footprint square(double x, double y, double half_m) {
  const core::LocalFrame f(kOrigin);
  world::Footprint fp;
  fp.shape = world::Shape::polygon;
  fp.ring = {f.to_latlon(x - half_m, y - half_m), f.to_latlon(x + half_m, y - half_m),
             f.to_latlon(x + half_m, y + half_m), f.to_latlon(x - half_m, y + half_m)};
  return fp;
}

world::AltitudeBand band(double lo_m, double hi_m) {
  world::AltitudeBand b;
  b.lower = {lo_m, core::AltitudeReference::amsl};
  b.upper = {hi_m, core::AltitudeReference::amsl};
  return b;
}

// One of each: what a router must avoid at some height and time, and what it never must.
world::World scene_world() {
  world::WorldData d;
  d.name = "scene";
  d.origin = kOrigin;
  d.terrain.flat_elevation_amsl_m = 0;
  auto add_volume = [&](std::string id, world::VolumeKind kind, double x, double lo, double hi,
                        world::TimeWindow w) {
    world::AirspaceVolume v;
    v.id = std::move(id);
    v.kind = kind;
    v.footprint = square(x, 0, 20);
    v.band = band(lo, hi);
    v.window = w;
    d.volumes.push_back(std::move(v));
  };
  add_volume("own", world::VolumeKind::own_operating, 0, 0, 100, {});
  add_volume("other-now", world::VolumeKind::reserved_other, 100, 0, 50, {0, 100});
  add_volume("other-later", world::VolumeKind::reserved_other, 200, 0, 50, {500, 600});
  add_volume("other-high", world::VolumeKind::reserved_other, 300, 60, 120, {});
  add_volume("no-fly", world::VolumeKind::no_fly, 400, 0, 1000, {});
  auto add_fence = [&](std::string id, bool inclusion, std::string needs, double x) {
    world::Geofence g;
    g.id = std::move(id);
    g.inclusion = inclusion;
    g.requires_function = std::move(needs);
    g.footprint = square(x, 100, 30);
    g.band = band(0, 200);
    d.fences.push_back(std::move(g));
  };
  add_fence("keep-in", true, "", 0);
  add_fence("keep-out", false, "", 100);
  add_fence("lidar-only", false, "precision_altitude", 200);
  world::Obstacle low;
  low.id = "mast-10";
  low.footprint = square(0, -100, 5);
  low.top = {10, core::AltitudeReference::amsl};
  world::Obstacle tall = low;
  tall.id = "mast-40";
  tall.footprint = square(100, -100, 5);
  tall.top = {40, core::AltitudeReference::amsl};
  d.obstacles = {low, tall};
  auto w = world::World::build(std::move(d));
  EXPECT_TRUE(w) << (w ? "" : w.error().message);
  return std::move(*w);
}

std::vector<std::string> ids_of(const world::World& w, const std::vector<KeepOutRef>& refs) {
  std::vector<std::string> out;
  for (const auto& r : refs) {
    switch (r.kind) {
      case KeepOutRef::Kind::volume: out.push_back(w.volumes()[r.index].id); break;
      case KeepOutRef::Kind::fence: out.push_back(w.fences()[r.index].id); break;
      case KeepOutRef::Kind::obstacle: out.push_back(w.obstacles()[r.index].id); break;
    }
  }
  return out;
}

std::vector<std::string> ids_of(const Scene& s) {
  std::vector<std::string> out;
  for (const auto& k : s.keep_outs) out.push_back(k.id);
  return out;
}

// The router cache of the planner keys on keep_out_refs and builds the scene only on a miss: the
// two must select the same keep-outs, in the same order, for every height, time and option.
TEST(WorldScene, KeepOutRefsNameTheKeepOutsOfTheSceneInItsOrder) {
  const world::World w = scene_world();
  WorldSceneOptions lidar;
  lidar.available_functions = {"precision_altitude"};
  WorldSceneOptions no_obstacles;
  no_obstacles.obstacles = false;
  WorldSceneOptions horizon;
  horizon.until_s = 550;
  for (const WorldSceneOptions* o : {&lidar, &no_obstacles, &horizon})
    for (double alt : {5.0, 25.0, 45.0, 70.0, 150.0})
      for (double t : {-10.0, 50.0, 550.0, 700.0})
        EXPECT_EQ(ids_of(w, keep_out_refs(w, alt, t, *o)),
                  ids_of(keep_outs_from_world(w, alt, t, *o)))
            << "alt " << alt << " t " << t;
  // And what they select, written out: at 25 m and t = 50 without LIDAR, the volume active now,
  // the no-fly zone, both exclusion fences and the mast taller than 25 m; never the own volume
  // or the inclusion fence.
  EXPECT_EQ(ids_of(w, keep_out_refs(w, 25, 50, {})),
            (std::vector<std::string>{"other-now", "no-fly", "keep-out", "lidar-only", "mast-40"}));
  EXPECT_EQ(ids_of(w, keep_out_refs(w, 25, 50, horizon)),
            (std::vector<std::string>{"other-now", "other-later", "no-fly", "keep-out",
                                      "lidar-only", "mast-40"}));
  EXPECT_EQ(ids_of(w, keep_out_refs(w, 70, 700, lidar)),
            (std::vector<std::string>{"other-high", "no-fly", "keep-out"}));
}

}  // namespace
}  // namespace haven::routing
