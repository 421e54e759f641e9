#pragma once
// Test-only: the miniature case study of planning_test.cpp as a real world::World (flat ground
// at 0 m AMSL), plus a random-world generator for properties. Header-only.
#include <string>
#include <vector>

#include "haven/core/geodesy.hpp"
#include "haven/world/world.hpp"

namespace haven::validation::testing {

inline constexpr core::LatLon kOrigin{37.4150, -122.0500};

inline world::Footprint rect(double x0, double y0, double x1, double y1) {
  const core::LocalFrame f(kOrigin);
  world::Footprint fp;
  fp.shape = world::Shape::polygon;
  fp.ring = {f.to_latlon(x0, y0), f.to_latlon(x1, y0), f.to_latlon(x1, y1), f.to_latlon(x0, y1)};
  return fp;
}

inline world::AirspaceVolume volume(std::string id, world::VolumeKind kind, world::Footprint fp,
                                    double lo_m, double hi_m, world::TimeWindow w = {}) {
  world::AirspaceVolume v;
  v.id = std::move(id);
  v.kind = kind;
  v.footprint = std::move(fp);
  v.band.lower = {lo_m, core::AltitudeReference::amsl};
  v.band.upper = {hi_m, core::AltitudeReference::amsl};
  v.window = w;
  return v;
}

inline world::LandingSite site(std::string id, double x, double y) {
  const core::LocalFrame f(kOrigin);
  world::LandingSite s;
  s.id = std::move(id);
  s.name = s.id;
  s.position = f.to_latlon(x, y);
  return s;
}

struct CaseOptions {
  bool fence = true;
  bool others = true;
};

// Own volume (-50..250, -50..150, 0..40 m), fence south (y -100..-80, needs precision_altitude),
// another aircraft's volume around the north-west pad, pads south / northwest / third, and the
// survey plan w1..w6 at 4 m.
inline world::WorldData case_world(CaseOptions o = {}) {
  const core::LocalFrame f(kOrigin);
  world::WorldData d;
  d.name = "mini-s1000";
  d.origin = kOrigin;
  d.terrain.flat_elevation_amsl_m = 0;
  d.datum.home_amsl_m = 0;
  d.volumes.push_back(
      volume("own", world::VolumeKind::own_operating, rect(-50, -50, 250, 150), 0, 40));
  if (o.others)
    d.volumes.push_back(
        volume("uas2", world::VolumeKind::reserved_other, rect(-300, 160, -50, 400), 0, 120));
  if (o.fence) {
    world::Geofence g;
    g.id = "south_fence";
    g.inclusion = false;
    g.footprint = rect(-400, -100, 600, -80);
    g.requires_function = "precision_altitude";
    d.fences.push_back(g);
  }
  d.sites = {site("south", 100, -150), site("northwest", -150, 250), site("third", 400, 300)};
  world::FlightPlan plan;
  plan.name = "survey";
  plan.allow_shortcuts = false;
  plan.survey_functions = {"survey"};
  plan.cruise_speed_mps = 3;
  const double xs[] = {0, 200, 200, 0, 0, 200};
  const double ys[] = {0, 0, 40, 40, 80, 80};
  for (int i = 0; i < 6; ++i) {
    world::PlanWaypoint w;
    w.name = "w" + std::to_string(i + 1);
    w.position = f.to_latlon(xs[i], ys[i]);
    w.altitude = {4, core::AltitudeReference::agl};
    w.speed_mps = 3;
    w.tags = {"survey"};
    if (i % 2 == 0) w.tags.insert("ad_allowed");
    plan.waypoints.push_back(w);
  }
  d.plans.push_back(plan);
  return d;
}

}  // namespace haven::validation::testing
