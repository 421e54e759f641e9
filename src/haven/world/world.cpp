#include "haven/world/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <boost/iterator/function_output_iterator.hpp>
#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/world/detail/geometry.hpp"

namespace haven::world {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;

std::string_view to_string(VolumeKind kind) {
  switch (kind) {
    case VolumeKind::own_operating: return "own_operating";
    case VolumeKind::reserved_other: return "reserved_other";
    case VolumeKind::no_fly: return "no_fly";
  }
  return "reserved_other";
}

std::optional<VolumeKind> parse_volume_kind(std::string_view text) {
  if (text == "own_operating" || text == "own" || text == "operating") {
    return VolumeKind::own_operating;
  }
  if (text == "reserved_other" || text == "reserved" || text == "other" || text == "utm_volume") {
    return VolumeKind::reserved_other;
  }
  if (text == "no_fly" || text == "prohibited" || text == "nofly") return VolumeKind::no_fly;
  return std::nullopt;
}

void merge(WorldData& into, WorldData more) {
  if (!more.name.empty()) into.name = std::move(more.name);
  if (more.origin) into.origin = more.origin;
  if (more.datum.geoid_offset_m != 0.0) into.datum.geoid_offset_m = more.datum.geoid_offset_m;
  if (more.datum.home_amsl_m) into.datum.home_amsl_m = more.datum.home_amsl_m;
  if (more.terrain.flat_elevation_amsl_m != 0.0) {
    into.terrain.flat_elevation_amsl_m = more.terrain.flat_elevation_amsl_m;
  }
  auto append = [](auto& a, auto& b) {
    a.insert(a.end(), std::make_move_iterator(b.begin()), std::make_move_iterator(b.end()));
  };
  append(into.terrain.tiles, more.terrain.tiles);
  append(into.waypoints, more.waypoints);
  append(into.plans, more.plans);
  append(into.sites, more.sites);
  append(into.volumes, more.volumes);
  append(into.fences, more.fences);
  append(into.obstacles, more.obstacles);
}

// --- the index ---------------------------------------------------------------------------
using BoxEntry = std::pair<Box2, std::size_t>;
using PointEntry = std::pair<Point2, std::size_t>;
using BoxTree = bgi::rtree<BoxEntry, bgi::rstar<16>>;
using PointTree = bgi::rtree<PointEntry, bgi::rstar<16>>;

struct World::Index {
  BoxTree volumes;
  BoxTree exclusion_fences;
  std::vector<std::size_t> inclusion_fences;  // always checked: a leg far away leaves them
  BoxTree obstacles;
  PointTree sites;
};

namespace {

using detail::Interval;

constexpr int kCircleSides = 32;
constexpr double kTouch = 1e-9;

template <typename Entity>
std::vector<BoxEntry> boxes_of(const std::vector<Entity>& entities) {
  std::vector<BoxEntry> out;
  out.reserve(entities.size());
  for (std::size_t i = 0; i < entities.size(); ++i)
    out.emplace_back(entities[i].footprint.enu_box, i);
  return out;
}

class Builder {
 public:
  explicit Builder(WorldData& data) : data_(data) {}

  core::Result<void> run(core::LocalFrame& frame, Terrain& terrain) {
    terrain = Terrain(data_.terrain);
    terrain_ = &terrain;
    check_terrain();
    // Home elevation: the world's, else the first plan's planned home.
    if (!data_.datum.home_amsl_m) {
      for (const auto& p : data_.plans) {
        if (p.home_amsl_m) {
          data_.datum.home_amsl_m = p.home_amsl_m;
          break;
        }
      }
    }
    const core::LatLon origin = choose_origin();
    const double origin_h = terrain.elevation_amsl_m(origin) + data_.datum.geoid_offset_m;
    frame = core::LocalFrame(origin, core::HeightEllipsoid{origin_h});
    frame_ = &frame;

    check_waypoints();
    check_plans();
    check_sites();
    check_volumes();
    check_fences();
    check_obstacles();
    if (diags_.has_errors()) {
      // Count before moving the list away (argument evaluation order is unspecified).
      const std::size_t n = diags_.error_count();
      std::string message = fmt::format("the world has {} problem{}", n, n == 1 ? "" : "s");
      return core::fail(core::ErrorKind::invalid, std::move(message), std::move(diags_));
    }
    return {};
  }

 private:
  core::LatLon choose_origin() const {
    if (data_.origin) return *data_.origin;
    for (const auto& p : data_.plans) {
      if (p.home && core::is_valid(*p.home)) return *p.home;
    }
    for (const auto& p : data_.plans) {
      for (const auto& w : p.waypoints) {
        if (w.has_position && core::is_valid(w.position)) return w.position;
      }
    }
    for (const auto& w : data_.waypoints) {
      if (core::is_valid(w.position)) return w.position;
    }
    for (const auto& s : data_.sites) {
      if (core::is_valid(s.position)) return s.position;
    }
    auto first_of = [](const Footprint& f) -> std::optional<core::LatLon> {
      if (f.shape == Shape::circle) return f.center;
      if (!f.ring.empty()) return f.ring.front();
      return std::nullopt;
    };
    for (const auto& v : data_.volumes) {
      if (auto p = first_of(v.footprint); p && core::is_valid(*p)) return *p;
    }
    for (const auto& v : data_.fences) {
      if (auto p = first_of(v.footprint); p && core::is_valid(*p)) return *p;
    }
    for (const auto& v : data_.obstacles) {
      if (auto p = first_of(v.footprint); p && core::is_valid(*p)) return *p;
    }
    return {};
  }

  void check_terrain() {
    if (!std::isfinite(data_.terrain.flat_elevation_amsl_m)) {
      diags_.error({}, "the flat terrain elevation must be a finite number");
    }
    if (!std::isfinite(data_.datum.geoid_offset_m) || std::abs(data_.datum.geoid_offset_m) > 200) {
      diags_.error({}, fmt::format("geoid offset {} m is not plausible (EGM96: −106 … +85 m)",
                                   data_.datum.geoid_offset_m));
    }
    for (const auto& t : data_.terrain.tiles) {
      const std::size_t n = static_cast<std::size_t>(t.samples_per_side);
      if (!t.heights_m || (n != 1201 && n != 3601) || t.heights_m->size() != n * n) {
        diags_.error({}, fmt::format("terrain tile {} has a wrong size", t.name()));
      }
    }
  }

  bool position_ok(const core::LatLon& p, const core::SourceLocation& where,
                   std::string_view what) {
    if (core::is_valid(p)) return true;
    diags_.error(where, fmt::format("{}: latitude {} / longitude {} is not a valid position "
                                    "(expected −90 … 90, −180 … 180)",
                                    what, p.lat_deg, p.lon_deg));
    return false;
  }

  Point2 enu(core::LatLon p) const {
    const core::Enu e = frame_->to_enu(p);
    return {e.east_m, e.north_m};
  }

  double terrain_at(core::LatLon p) const { return terrain_->elevation_amsl_m(p); }

  std::optional<double> amsl(const core::Altitude& a, core::LatLon where,
                             const core::SourceLocation& loc, std::string_view what) {
    if (std::isnan(a.value_m)) {
      diags_.error(loc, fmt::format("{}: the altitude is not a number", what));
      return std::nullopt;
    }
    if (std::isinf(a.value_m)) return a.value_m;
    auto r = core::to_amsl(a, data_.datum, core::HeightAmsl{terrain_at(where)});
    if (!r) {
      diags_.error(loc, fmt::format("{}: {}", what, r.error().message),
                   "give the home position (a plan's plannedHomePosition or the world's "
                   "home_amsl_m), or use AMSL / AGL / W84");
      return std::nullopt;
    }
    return r->m;
  }

  void check_waypoints() {
    for (auto& w : data_.waypoints) {
      if (w.name.empty()) diags_.error(w.source, "a named waypoint needs a name");
      auto [it, fresh] = waypoint_names_.emplace(w.name, &w);
      if (!fresh && !w.name.empty()) {
        diags_.error(
            w.source, fmt::format("waypoint '{}' is defined twice", w.name),
            it->second->source.file.empty()
                ? std::string{}
                : fmt::format("first at {}:{}", it->second->source.file, it->second->source.line));
      }
      if (!position_ok(w.position, w.source, fmt::format("waypoint '{}'", w.name))) continue;
      w.enu = enu(w.position);
      if (auto a = amsl(w.altitude, w.position, w.source, fmt::format("waypoint '{}'", w.name))) {
        w.alt_amsl_m = *a;
      }
    }
  }

  void check_plans() {
    std::vector<std::string> known;
    for (const auto& w : data_.waypoints) known.push_back(w.name);
    std::map<std::string, const FlightPlan*> names;
    for (auto& plan : data_.plans) {
      if (!names.emplace(plan.name, &plan).second) {
        diags_.error(plan.source, fmt::format("flight plan '{}' is defined twice", plan.name));
      }
      if (!(plan.cruise_speed_mps > 0) || !std::isfinite(plan.cruise_speed_mps)) {
        diags_.error(plan.source, fmt::format("flight plan '{}': cruise speed {} m/s must be "
                                              "positive",
                                              plan.name, plan.cruise_speed_mps));
      }
      if (plan.home) position_ok(*plan.home, plan.source, "planned home");
      std::size_t i = 0;
      for (auto& w : plan.waypoints) {
        ++i;
        const std::string what = w.name.empty()
                                     ? fmt::format("plan '{}' waypoint {}", plan.name, i)
                                     : fmt::format("plan '{}' waypoint '{}'", plan.name, w.name);
        if (!w.name.empty() && !w.has_position) {
          auto it = waypoint_names_.find(w.name);
          if (it == waypoint_names_.end()) {
            diags_.error(w.source, fmt::format("unknown waypoint name '{}'", w.name),
                         core::did_you_mean(w.name, known));
            continue;
          }
          w.position = it->second->position;
          w.altitude = it->second->altitude;
          w.has_position = true;
        }
        if (!w.has_position) {
          diags_.error(w.source, fmt::format("{}: needs a position or a waypoint name", what));
          continue;
        }
        if (!(w.speed_mps >= 0) || !std::isfinite(w.speed_mps)) {
          diags_.error(w.source, fmt::format("{}: speed {} m/s must be ≥ 0", what, w.speed_mps));
        }
        if (!std::isfinite(w.value) || !std::isfinite(w.hold_s) || w.hold_s < 0) {
          diags_.error(w.source,
                       fmt::format("{}: value and hold time must be finite (hold ≥ 0)", what));
        }
        if (!position_ok(w.position, w.source, what)) continue;
        w.enu = enu(w.position);
        if (auto a = amsl(w.altitude, w.position, w.source, what)) w.alt_amsl_m = *a;
      }
    }
  }

  void check_sites() {
    std::map<std::string, const LandingSite*> ids;
    for (auto& s : data_.sites) {
      if (s.id.empty()) diags_.error(s.source, "a landing site needs an id");
      if (!ids.emplace(s.id, &s).second) {
        diags_.error(s.source, fmt::format("landing site '{}' is defined twice", s.id));
      }
      const std::string what = fmt::format("landing site '{}'", s.id);
      if (!position_ok(s.position, s.source, what)) continue;
      s.enu = enu(s.position);
      if (s.elevation_amsl_m && !std::isfinite(*s.elevation_amsl_m)) {
        diags_.error(s.source, fmt::format("{}: elevation must be finite", what));
      }
      s.ground_amsl_m = s.elevation_amsl_m.value_or(terrain_at(s.position));
      for (auto& route : s.routes) {
        for (auto& p : route.points) {
          if (!position_ok(p.position, s.source, what + " route '" + route.name + "'")) continue;
          p.enu = enu(p.position);
          if (auto a = amsl(p.altitude, p.position, s.source, what)) p.alt_amsl_m = *a;
        }
      }
    }
  }

  bool footprint(Footprint& f, const core::SourceLocation& where, const std::string& what) {
    if (f.shape == Shape::circle) {
      if (!position_ok(f.center, where, what)) return false;
      if (!(f.radius_m > 0) || !std::isfinite(f.radius_m)) {
        diags_.error(where,
                     fmt::format("{}: circle radius {} m must be positive", what, f.radius_m));
        return false;
      }
      f.enu_center = enu(f.center);
      // Circumscribed polygon: its edges are tangent-ish outside the circle, so it covers it.
      const double r = f.radius_m / std::cos(std::numbers::pi / kCircleSides);
      f.enu_polygon.clear();
      for (int k = kCircleSides; k >= 0; --k) {  // clockwise, closed
        const double a = 2 * std::numbers::pi * (k % kCircleSides) / kCircleSides;
        bg::append(f.enu_polygon.outer(),
                   Point2(f.enu_center.x() + r * std::cos(a), f.enu_center.y() + r * std::sin(a)));
      }
      f.enu_box = Box2(Point2(f.enu_center.x() - f.radius_m, f.enu_center.y() - f.radius_m),
                       Point2(f.enu_center.x() + f.radius_m, f.enu_center.y() + f.radius_m));
      return true;
    }
    // Drop a repeated closing vertex (GeoJSON rings are closed, QGC/ASTM ones are not).
    if (f.ring.size() >= 2 && f.ring.front() == f.ring.back()) f.ring.pop_back();
    if (f.ring.size() < 3) {
      diags_.error(where, fmt::format("{}: a polygon needs at least 3 distinct vertices, got {}",
                                      what, f.ring.size()));
      return false;
    }
    for (const auto& p : f.ring) {
      if (!position_ok(p, where, what)) return false;
    }
    // Boost.Geometry throws on some degenerate input (e.g. a centroid of zero area): a located
    // error, never an exception out of build().
    try {
      return polygon_footprint(f, where, what);
    } catch (const std::exception& e) {
      diags_.error(where, fmt::format("{}: the polygon cannot be used: {}", what, e.what()));
      return false;
    }
  }

  bool polygon_footprint(Footprint& f, const core::SourceLocation& where, const std::string& what) {
    Polygon2 poly;
    for (const auto& p : f.ring) bg::append(poly.outer(), enu(p));
    bg::append(poly.outer(), enu(f.ring.front()));
    bg::correct(poly);
    std::string reason;
    if (!bg::is_valid(poly, reason)) {
      diags_.error(where, fmt::format("{}: the polygon is not valid: {}", what, reason),
                   "edges must not cross or touch; list the vertices in order around the outline");
      return false;
    }
    // Keep the given ring in the normalised (clockwise) order too.
    if (bg::area(poly) > 0) {
      Polygon2 given;
      for (const auto& p : f.ring) bg::append(given.outer(), enu(p));
      bg::append(given.outer(), enu(f.ring.front()));
      // Boost's clockwise polygons have positive area; a reversed input has negative area.
      if (bg::area(given) < 0) std::reverse(f.ring.begin(), f.ring.end());
    }
    f.enu_polygon = std::move(poly);
    f.enu_box = bg::return_envelope<Box2>(f.enu_polygon);
    bg::centroid(f.enu_polygon, f.enu_center);
    return true;
  }

  core::LatLon centroid_latlon(const Footprint& f) const {
    if (f.shape == Shape::circle) return f.center;
    return frame_->to_latlon(f.enu_center.x(), f.enu_center.y());
  }

  void band(AltitudeBand& b, const Footprint& f, const core::SourceLocation& where,
            const std::string& what) {
    const core::LatLon c = centroid_latlon(f);
    auto lo = amsl(b.lower, c, where, what + " lower limit");
    auto hi = amsl(b.upper, c, where, what + " upper limit");
    if (!lo || !hi) return;
    b.lower_amsl_m = *lo;
    b.upper_amsl_m = *hi;
    if (*lo > *hi) {
      diags_.error(where,
                   fmt::format("{}: lower limit {} m {} is above upper limit {} m {} "
                               "({:.1f} m > {:.1f} m AMSL)",
                               what, b.lower.value_m, core::to_string(b.lower.reference),
                               b.upper.value_m, core::to_string(b.upper.reference), *lo, *hi));
    }
  }

  void window(const TimeWindow& w, const core::SourceLocation& where, const std::string& what) {
    if (std::isnan(w.start_s) || std::isnan(w.end_s)) {
      diags_.error(where, fmt::format("{}: time window bounds must be numbers", what));
    } else if (w.end_s < w.start_s) {
      diags_.error(where, fmt::format("{}: time window ends ({}) before it starts ({})", what,
                                      w.end_s, w.start_s));
    }
  }

  template <typename Entity>
  void unique(std::map<std::string, const Entity*>& ids, const Entity& e, std::string_view what) {
    if (e.id.empty()) diags_.error(e.source, fmt::format("a {} needs an id", what));
    if (!ids.emplace(e.id, &e).second) {
      diags_.error(e.source, fmt::format("{} '{}' is defined twice", what, e.id));
    }
  }

  void check_volumes() {
    std::map<std::string, const AirspaceVolume*> ids;
    for (auto& v : data_.volumes) {
      unique(ids, v, "volume");
      const std::string what = fmt::format("volume '{}'", v.id);
      window(v.window, v.source, what);
      if (footprint(v.footprint, v.source, what)) band(v.band, v.footprint, v.source, what);
    }
  }

  void check_fences() {
    std::map<std::string, const Geofence*> ids;
    for (auto& v : data_.fences) {
      unique(ids, v, "geofence");
      const std::string what = fmt::format("geofence '{}'", v.id);
      if (footprint(v.footprint, v.source, what)) band(v.band, v.footprint, v.source, what);
    }
  }

  void check_obstacles() {
    std::map<std::string, const Obstacle*> ids;
    for (auto& v : data_.obstacles) {
      unique(ids, v, "obstacle");
      const std::string what = fmt::format("obstacle '{}'", v.id);
      if (!footprint(v.footprint, v.source, what)) continue;
      if (auto top = amsl(v.top, centroid_latlon(v.footprint), v.source, what + " top")) {
        v.top_amsl_m = *top;
      }
    }
  }

  WorldData& data_;
  const core::LocalFrame* frame_ = nullptr;
  const Terrain* terrain_ = nullptr;
  core::Diagnostics diags_;
  std::map<std::string, const NamedWaypoint*> waypoint_names_;
};

// The piece of `pieces` that also lies in `[lo, hi]`; nullopt when none is longer than kTouch.
std::optional<Interval> first_overlap(const detail::Pieces& pieces, Interval limit) {
  for (const Interval& p : pieces) {
    const double a = std::max(p.from, limit.from);
    const double b = std::min(p.to, limit.to);
    if (b - a > kTouch) return Interval{a, b};
  }
  return std::nullopt;
}

// The s ∈ [0,1] where the linear value v(s) = v0 + s (v1 − v0) lies in [lo, hi].
Interval linear_within(double v0, double v1, double lo, double hi) {
  const double dv = v1 - v0;
  if (dv == 0.0) {
    return (v0 >= lo && v0 <= hi) ? Interval{0.0, 1.0} : Interval{1.0, 0.0};
  }
  double s_lo = (lo - v0) / dv;
  double s_hi = (hi - v0) / dv;
  if (std::isnan(s_lo)) s_lo = dv > 0 ? -kInf : kInf;  // lo = ±inf handled by the division
  if (std::isnan(s_hi)) s_hi = dv > 0 ? kInf : -kInf;
  if (s_lo > s_hi) std::swap(s_lo, s_hi);
  return Interval{std::max(0.0, s_lo), std::min(1.0, s_hi)};
}

Interval intersect(Interval a, Interval b) {
  return Interval{std::max(a.from, b.from), std::min(a.to, b.to)};
}

}  // namespace

World::World()
    : data_(std::make_shared<const WorldData>()),
      terrain_(std::make_shared<const Terrain>()),
      index_(std::make_shared<const Index>()) {}

core::Result<World> World::build(WorldData data) {
  World w;
  Terrain terrain;
  Builder builder(data);
  if (auto ok = builder.run(w.frame_, terrain); !ok) return std::unexpected(ok.error());
  auto index = std::make_shared<Index>();
  index->volumes = BoxTree(boxes_of(data.volumes));
  std::vector<BoxEntry> exclusions;
  for (std::size_t i = 0; i < data.fences.size(); ++i) {
    if (data.fences[i].inclusion)
      index->inclusion_fences.push_back(i);
    else
      exclusions.emplace_back(data.fences[i].footprint.enu_box, i);
  }
  index->exclusion_fences = BoxTree(exclusions);
  index->obstacles = BoxTree(boxes_of(data.obstacles));
  std::vector<PointEntry> sites;
  for (std::size_t i = 0; i < data.sites.size(); ++i) sites.emplace_back(data.sites[i].enu, i);
  index->sites = PointTree(sites);
  w.terrain_ = std::make_shared<const Terrain>(std::move(terrain));
  w.data_ = std::make_shared<const WorldData>(std::move(data));
  w.index_ = std::move(index);
  return w;
}

const NamedWaypoint* World::find_waypoint(std::string_view name) const {
  for (const auto& w : data_->waypoints) {
    if (w.name == name) return &w;
  }
  return nullptr;
}

const FlightPlan* World::find_plan(std::string_view name) const {
  if (name.empty()) return data_->plans.empty() ? nullptr : &data_->plans.front();
  for (const auto& p : data_->plans) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

const LandingSite* World::find_site(std::string_view id) const {
  for (const auto& s : data_->sites) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

const AirspaceVolume* World::find_volume(std::string_view id) const {
  for (const auto& v : data_->volumes) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

Point2 World::to_enu(core::LatLon position) const {
  const core::Enu e = frame_.to_enu(position);
  return {e.east_m, e.north_m};
}

core::LatLon World::to_latlon(Point2 enu) const { return frame_.to_latlon(enu.x(), enu.y()); }

double World::terrain_amsl_m(Point2 enu) const {
  if (terrain_->flat()) return terrain_->data().flat_elevation_amsl_m;
  return terrain_->elevation_amsl_m(to_latlon(enu));
}

double World::terrain_amsl_m(core::LatLon position) const {
  return terrain_->elevation_amsl_m(position);
}

core::Result<double> World::to_amsl_m(const core::Altitude& altitude, core::LatLon where) const {
  auto r = core::to_amsl(altitude, data_->datum, core::HeightAmsl{terrain_amsl_m(where)});
  if (!r) return std::unexpected(r.error());
  return r->m;
}

namespace {

// Whether volume `v` contains the point at its time (boundaries count as inside).
bool contains(const AirspaceVolume& v, const FlightPoint& p) {
  if (!v.window.contains(p.t_s)) return false;
  if (p.alt_amsl_m < v.band.lower_amsl_m || p.alt_amsl_m > v.band.upper_amsl_m) return false;
  return detail::covers(v.footprint, p.enu);
}

}  // namespace

std::vector<std::size_t> World::volumes_meeting(const Box2& region) const {
  std::vector<std::size_t> out;
  index_->volumes.query(
      bgi::intersects(region),
      boost::make_function_output_iterator([&](const BoxEntry& e) { out.push_back(e.second); }));
  std::sort(out.begin(), out.end());
  return out;
}

bool World::volume_contains(std::size_t index, const FlightPoint& p) const {
  const AirspaceVolume& v = data_->volumes[index];
  // The box first, as the R*-tree's point query of volumes_at filters.
  return bg::intersects(p.enu, v.footprint.enu_box) && contains(v, p);
}

std::vector<std::size_t> World::volumes_at(const FlightPoint& p, Lookup lookup) const {
  std::vector<std::size_t> out;
  auto test = [&](std::size_t i) {
    if (contains(data_->volumes[i], p)) out.push_back(i);
  };
  if (lookup == Lookup::linear) {
    for (std::size_t i = 0; i < data_->volumes.size(); ++i) test(i);
  } else {
    index_->volumes.query(bgi::intersects(p.enu), boost::make_function_output_iterator(
                                                      [&](const BoxEntry& e) { test(e.second); }));
    std::sort(out.begin(), out.end());
  }
  return out;
}

namespace {

template <typename Test>
void query_segment(const BoxTree& tree, std::size_t count, const FlightPoint& a,
                   const FlightPoint& b, Lookup lookup, Test&& test) {
  if (lookup == Lookup::linear) {
    for (std::size_t i = 0; i < count; ++i) test(i);
    return;
  }
  const Segment2 seg(a.enu, b.enu);
  tree.query(bgi::intersects(seg),
             boost::make_function_output_iterator([&](const BoxEntry& e) { test(e.second); }));
}

}  // namespace

std::vector<Crossing> World::volumes_crossed(const FlightPoint& a, const FlightPoint& b,
                                             Lookup lookup) const {
  std::vector<Crossing> out;
  detail::Pieces pieces;
  query_segment(index_->volumes, data_->volumes.size(), a, b, lookup, [&](std::size_t i) {
    const AirspaceVolume& v = data_->volumes[i];
    Interval limit = linear_within(a.t_s, b.t_s, v.window.start_s, v.window.end_s);
    if (limit.to - limit.from <= kTouch) return;
    limit = intersect(
        limit, linear_within(a.alt_amsl_m, b.alt_amsl_m, v.band.lower_amsl_m, v.band.upper_amsl_m));
    if (limit.to - limit.from <= kTouch) return;
    pieces.clear();
    detail::inside_pieces(v.footprint, a.enu, b.enu, pieces);
    if (auto hit = first_overlap(pieces, limit)) out.push_back({i, hit->from, hit->to});
  });
  std::sort(out.begin(), out.end(),
            [](const Crossing& x, const Crossing& y) { return x.index < y.index; });
  return out;
}

std::vector<Crossing> World::fences_crossed(const FlightPoint& a, const FlightPoint& b,
                                            Lookup lookup) const {
  std::vector<Crossing> out;
  detail::Pieces pieces;
  auto exclusion = [&](std::size_t i) {
    const Geofence& f = data_->fences[i];
    if (f.inclusion) return;
    const Interval limit =
        linear_within(a.alt_amsl_m, b.alt_amsl_m, f.band.lower_amsl_m, f.band.upper_amsl_m);
    if (limit.to - limit.from <= kTouch) return;
    pieces.clear();
    detail::inside_pieces(f.footprint, a.enu, b.enu, pieces);
    if (auto hit = first_overlap(pieces, limit)) out.push_back({i, hit->from, hit->to});
  };
  query_segment(index_->exclusion_fences, data_->fences.size(), a, b, lookup, exclusion);
  for (std::size_t i : index_->inclusion_fences) {
    const Geofence& f = data_->fences[i];
    const Interval limit =
        linear_within(a.alt_amsl_m, b.alt_amsl_m, f.band.lower_amsl_m, f.band.upper_amsl_m);
    pieces.clear();
    detail::inside_pieces(f.footprint, a.enu, b.enu, pieces);
    // Inside = inside horizontally and within the band; a violation is any gap of that.
    double cursor = 0.0;
    std::optional<Interval> gap;
    for (const Interval& p : pieces) {
      const Interval q = intersect(p, limit);
      if (!(q.to - q.from > kTouch)) continue;
      if (q.from - cursor > kTouch) {
        gap = Interval{cursor, q.from};
        break;
      }
      cursor = std::max(cursor, q.to);
    }
    if (!gap && 1.0 - cursor > kTouch) gap = Interval{cursor, 1.0};
    if (gap) out.push_back({i, gap->from, gap->to});
  }
  std::sort(out.begin(), out.end(),
            [](const Crossing& x, const Crossing& y) { return x.index < y.index; });
  return out;
}

std::vector<Crossing> World::obstacles_hit(const FlightPoint& a, const FlightPoint& b,
                                           Lookup lookup) const {
  std::vector<Crossing> out;
  detail::Pieces pieces;
  query_segment(index_->obstacles, data_->obstacles.size(), a, b, lookup, [&](std::size_t i) {
    const Obstacle& o = data_->obstacles[i];
    const Interval limit = linear_within(a.alt_amsl_m, b.alt_amsl_m, -kInf, o.top_amsl_m);
    if (limit.to - limit.from <= kTouch) return;
    pieces.clear();
    detail::inside_pieces(o.footprint, a.enu, b.enu, pieces);
    if (auto hit = first_overlap(pieces, limit)) out.push_back({i, hit->from, hit->to});
  });
  std::sort(out.begin(), out.end(),
            [](const Crossing& x, const Crossing& y) { return x.index < y.index; });
  return out;
}

TerrainClearance World::clearance(const FlightPoint& a, const FlightPoint& b, double step_m) const {
  TerrainClearance out;
  if (terrain_->flat()) {
    const double g = terrain_->data().flat_elevation_amsl_m;
    const double ha = a.alt_amsl_m - g, hb = b.alt_amsl_m - g;
    out.min_agl_m = std::min(ha, hb);
    out.at_fraction = ha <= hb ? 0.0 : 1.0;
    return out;
  }
  const double length = bg::distance(a.enu, b.enu);
  const double step =
      std::max(0.1, std::min(step_m > 0 ? step_m : 10.0, terrain_->resolution_m() / 2));
  const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
  for (int k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    const Point2 p(a.enu.x() + s * (b.enu.x() - a.enu.x()),
                   a.enu.y() + s * (b.enu.y() - a.enu.y()));
    const double h = a.alt_amsl_m + s * (b.alt_amsl_m - a.alt_amsl_m) - terrain_amsl_m(p);
    if (h < out.min_agl_m) {
      out.min_agl_m = h;
      out.at_fraction = s;
    }
  }
  return out;
}

std::vector<SiteDistance> World::sites_near(Point2 enu, double radius_m, bool open_only,
                                            Lookup lookup) const {
  std::vector<SiteDistance> out;
  auto test = [&](std::size_t i) {
    const LandingSite& s = data_->sites[i];
    if (open_only && !s.open) return;
    const double d = bg::distance(enu, s.enu);
    if (d <= radius_m) out.push_back({i, d});
  };
  if (lookup == Lookup::linear) {
    for (std::size_t i = 0; i < data_->sites.size(); ++i) test(i);
  } else {
    const Box2 box(Point2(enu.x() - radius_m, enu.y() - radius_m),
                   Point2(enu.x() + radius_m, enu.y() + radius_m));
    index_->sites.query(bgi::intersects(box), boost::make_function_output_iterator(
                                                  [&](const PointEntry& e) { test(e.second); }));
  }
  std::sort(out.begin(), out.end(), [](const SiteDistance& x, const SiteDistance& y) {
    return x.distance_m != y.distance_m ? x.distance_m < y.distance_m : x.index < y.index;
  });
  return out;
}

}  // namespace haven::world
