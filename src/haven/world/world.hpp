#pragma once
// The in-memory world the Decision Maker plans in (decision.md "World"; the paper's on-board
// database, Section 6): named waypoints, flight plans, landing sites, 4-D airspace volumes,
// geofences, terrain and obstacles, with the indexed queries the planner asks every cycle.
//
// Two layers:
//   - `WorldData`: plain values as the formats and the database hold them (lat/lon in degrees,
//     altitudes with their reference, times in seconds). Importers fill it; `World::build`
//     checks it.
//   - `World`: built once from WorldData, immutable afterwards. Every position is also in the
//     world's local ENU frame in metres (Boost.Geometry types, x = east, y = north), every
//     altitude also in metres AMSL, every name resolved, and R*-trees index volumes, fences,
//     obstacles and landing sites. Copies share the (immutable) index; reads are thread-safe.
//
// Conventions: time is UTC seconds since the Unix epoch (`t_s`); a missing bound is ±infinity.
// Altitudes given AGL are resolved against the terrain: for a waypoint at its own position, for
// a volume's or fence's limit at the centroid of its footprint (the limits of one volume are one
// AMSL band; over a flat world this is exact). Circles are kept as circles for the queries and
// also offered as a circumscribed 32-gon (`Footprint::enu_polygon`), which covers the circle, so a
// router that avoids the polygon avoids the circle.
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <boost/geometry/geometries/segment.hpp>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/core/geodesy.hpp"
#include "haven/world/terrain.hpp"

namespace haven::world {

// --- local-frame geometry (metres; x = east, y = north) ------------------------------------
using Point2 = boost::geometry::model::d2::point_xy<double>;
// Clockwise, closed (Boost.Geometry's default); every stored polygon passed
// boost::geometry::correct and is_valid.
using Polygon2 = boost::geometry::model::polygon<Point2>;
using Box2 = boost::geometry::model::box<Point2>;
using Segment2 = boost::geometry::model::segment<Point2>;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// A closed interval of UTC seconds; the default is "always".
struct TimeWindow {
  double start_s = -kInf;
  double end_s = kInf;
  bool contains(double t_s) const { return t_s >= start_s && t_s <= end_s; }
  bool overlaps(double from_s, double to_s) const { return from_s <= end_s && to_s >= start_s; }
  friend bool operator==(const TimeWindow&, const TimeWindow&) = default;
};

enum class Shape { polygon, circle };

// A horizontal outline: a polygon (outer ring, either winding, no repeated closing vertex, no
// holes) or a circle.
struct Footprint {
  Shape shape = Shape::polygon;
  std::vector<core::LatLon> ring;  // polygon vertices as given (after `correct`: clockwise)
  core::LatLon center;             // circle
  double radius_m = 0.0;           // circle
  // Filled by World::build:
  Polygon2 enu_polygon;  // the polygon, or a circumscribed 32-gon of the circle
  Point2 enu_center{0, 0};
  Box2 enu_box{Point2{0, 0}, Point2{0, 0}};
};

// Lower and upper limit of a volume, each with its reference; `*_amsl_m` filled by build.
struct AltitudeBand {
  core::Altitude lower{0.0, core::AltitudeReference::agl};
  core::Altitude upper{kInf, core::AltitudeReference::amsl};
  double lower_amsl_m = -kInf;
  double upper_amsl_m = kInf;
};

// --- entities ------------------------------------------------------------------------------
struct NamedWaypoint {
  std::string name;  // unique in the world; what plans refer to
  core::LatLon position;
  core::Altitude altitude{0.0, core::AltitudeReference::agl};
  core::SourceLocation source;
  Point2 enu{0, 0};         // build
  double alt_amsl_m = 0.0;  // build
};

namespace tags {
inline constexpr std::string_view kSurvey = "survey";         // the leg needs the survey functions
inline constexpr std::string_view kNoSkip = "no_skip";        // no shortcut past this waypoint
inline constexpr std::string_view kAdAllowed = "ad_allowed";  // active diagnosis may fly here
}  // namespace tags

// MAVLink MAV_CMD of a plan item (formats.md §3); only position items become waypoints.
enum class WaypointCommand { waypoint = 16, loiter_time = 19, land = 21, takeoff = 22 };

struct PlanWaypoint {
  std::string name;          // non-empty: a reference to a NamedWaypoint (position, altitude
                             // taken from it unless `position` is given too)
  bool has_position = true;  // false: by name only
  core::LatLon position;
  core::Altitude altitude{0.0, core::AltitudeReference::above_home};
  double speed_mps = 0.0;  // 0: the plan's cruise speed
  std::set<std::string> tags;
  double value = 1.0;  // what the goal at this waypoint is worth (sacrificed by a shortcut)
  WaypointCommand command = WaypointCommand::waypoint;
  double hold_s = 0.0;  // loiter time (command 19) or hold (16)
  core::SourceLocation source;
  // build:
  Point2 enu{0, 0};
  double alt_amsl_m = 0.0;
  bool has(std::string_view tag) const { return tags.count(std::string(tag)) > 0; }
};

struct FlightPlan {
  std::string name;
  std::vector<PlanWaypoint> waypoints;
  double cruise_speed_mps = 5.0;
  bool allow_shortcuts = true;                // mission-level "the profile allows skipping"
  std::vector<std::string> survey_functions;  // what a `survey` leg needs, e.g. precision_altitude
  std::optional<core::LatLon> home;           // planned home (`.plan` plannedHomePosition)
  std::optional<double> home_amsl_m;
  core::SourceLocation source;
};

struct RoutePoint {
  core::LatLon position;
  core::Altitude altitude{0.0, core::AltitudeReference::agl};
  Point2 enu{0, 0};         // build
  double alt_amsl_m = 0.0;  // build
};

// A stored emergency route to a landing site, flown from its first point to the site.
struct EmergencyRoute {
  std::string name;
  std::vector<RoutePoint> points;
};

struct LandingSite {
  std::string id;  // unique among sites
  std::string name;
  std::string kind = "helipad";  // helipad, field, rally, …
  core::LatLon position;
  std::optional<double> elevation_amsl_m;  // nullopt: the terrain's
  bool open = true;
  std::vector<EmergencyRoute> routes;
  core::SourceLocation source;
  Point2 enu{0, 0};            // build
  double ground_amsl_m = 0.0;  // build: elevation, or the terrain's
};

enum class VolumeKind {
  own_operating,   // the own operating volume (UTM, blue in the paper's Figure 8)
  reserved_other,  // reserved for another aircraft (yellow, orange)
  no_fly,          // prohibited for everyone
};
std::string_view to_string(VolumeKind kind);
std::optional<VolumeKind> parse_volume_kind(std::string_view text);

struct AirspaceVolume {
  std::string id;  // unique among volumes
  std::string name;
  VolumeKind kind = VolumeKind::reserved_other;
  std::string owner;  // operator or aircraft; empty when not known
  Footprint footprint;
  AltitudeBand band;
  TimeWindow window;
  core::SourceLocation source;
};

struct Geofence {
  std::string id;  // unique among fences
  std::string name;
  bool inclusion = false;  // true: keep in; false: keep out
  Footprint footprint;
  AltitudeBand band;  // where the fence applies vertically (default: all heights)
  // Crossing an exclusion fence is forbidden, unless this is non-empty: then it is allowed when
  // this function (of the FML model, e.g. "precision_altitude") is available.
  std::string requires_function;
  core::SourceLocation source;
};

struct Obstacle {
  std::string id;
  std::string name;
  Footprint footprint;
  core::Altitude top{0.0, core::AltitudeReference::agl};  // height of the top
  core::SourceLocation source;
  double top_amsl_m = 0.0;  // build
};

// Everything a world holds, as the sources give it.
struct WorldData {
  std::string name;
  // The ENU origin; nullopt: the plan's home, else the first position found.
  std::optional<core::LatLon> origin;
  core::VerticalDatum datum;  // geoid offset; home elevation (AMSL) for above-home heights
  TerrainData terrain;
  std::vector<NamedWaypoint> waypoints;
  std::vector<FlightPlan> plans;
  std::vector<LandingSite> sites;
  std::vector<AirspaceVolume> volumes;
  std::vector<Geofence> fences;
  std::vector<Obstacle> obstacles;
};

// Appends `more` to `into` (the order of each list is kept). Settings of `more` that are set
// (origin, home, geoid offset when non-zero, name, terrain tiles) override.
void merge(WorldData& into, WorldData more);

// --- queries -------------------------------------------------------------------------------
// A point of a flight in the local frame: where, how high (AMSL) and when.
struct FlightPoint {
  Point2 enu{0, 0};
  double alt_amsl_m = 0.0;
  double t_s = 0.0;
};

// The part of a leg a → b (flown at constant speed and climb rate, t from a.t_s to b.t_s)
// that lies in an entity; fractions of the leg, 0 = a, 1 = b, enter < exit. For an inclusion
// fence: the first part that lies outside it.
struct Crossing {
  std::size_t index = 0;  // into volumes(), fences() or obstacles()
  double enter_fraction = 0.0;
  double exit_fraction = 0.0;
};

struct SiteDistance {
  std::size_t index = 0;  // into sites()
  double distance_m = 0.0;
};

struct TerrainClearance {
  double min_agl_m = kInf;   // the lowest height above terrain along the leg
  double at_fraction = 0.0;  // where it is
};

// Whether a query uses the R*-tree or looks at every entity (for benchmarks and oracles; both
// give the same answer).
enum class Lookup { indexed, linear };

class World {
 public:
  World();  // empty, flat at 0 m, origin 0°,0°

  // Checks and completes `data`: every problem (duplicate ids, unknown waypoint names,
  // invalid or self-intersecting polygons, lower limit above upper, a time window that ends
  // before it starts, heights whose reference cannot be converted, non-finite numbers) is a
  // located diagnostic in the error (ErrorKind::invalid). Polygons of either winding are
  // accepted and normalised.
  static core::Result<World> build(WorldData data);

  const WorldData& data() const { return *data_; }
  const core::LocalFrame& frame() const { return frame_; }
  const std::vector<NamedWaypoint>& waypoints() const { return data_->waypoints; }
  const std::vector<FlightPlan>& plans() const { return data_->plans; }
  const std::vector<LandingSite>& sites() const { return data_->sites; }
  const std::vector<AirspaceVolume>& volumes() const { return data_->volumes; }
  const std::vector<Geofence>& fences() const { return data_->fences; }
  const std::vector<Obstacle>& obstacles() const { return data_->obstacles; }
  const Terrain& terrain() const { return *terrain_; }

  const NamedWaypoint* find_waypoint(std::string_view name) const;
  const FlightPlan* find_plan(std::string_view name) const;  // "" → the first plan
  const LandingSite* find_site(std::string_view id) const;
  const AirspaceVolume* find_volume(std::string_view id) const;

  // Conversions in this world's frame and datum.
  Point2 to_enu(core::LatLon position) const;
  core::LatLon to_latlon(Point2 enu) const;
  double terrain_amsl_m(Point2 enu) const;
  double terrain_amsl_m(core::LatLon position) const;
  // Fails only for above-home without a home elevation.
  core::Result<double> to_amsl_m(const core::Altitude& altitude, core::LatLon where) const;

  // Volumes containing the point at its time (boundaries count as inside), ascending index.
  std::vector<std::size_t> volumes_at(const FlightPoint& point,
                                      Lookup lookup = Lookup::indexed) const;
  // The same question for many points of one region, asked in two halves: the volumes whose
  // footprint box meets `region` (ascending index; one R*-tree query), then for each of them
  // whether it contains a point of the region — exactly the test volumes_at makes. A sampling
  // checker asks the first once per leg instead of querying the tree at every sample.
  std::vector<std::size_t> volumes_meeting(const Box2& region) const;
  bool volume_contains(std::size_t index, const FlightPoint& point) const;
  // Volumes a leg passes through while they are active; ascending index, one Crossing per
  // volume (its first piece). Pieces shorter than 1e-9 of the leg (touching) do not count.
  std::vector<Crossing> volumes_crossed(const FlightPoint& from, const FlightPoint& to,
                                        Lookup lookup = Lookup::indexed) const;
  // Fences a leg violates: enters an exclusion fence's interior (within its band), or leaves an
  // inclusion fence. Whether the violation is allowed (`requires_function`) is the caller's.
  std::vector<Crossing> fences_crossed(const FlightPoint& from, const FlightPoint& to,
                                       Lookup lookup = Lookup::indexed) const;
  // Obstacles a leg passes through below their top.
  std::vector<Crossing> obstacles_hit(const FlightPoint& from, const FlightPoint& to,
                                      Lookup lookup = Lookup::indexed) const;
  // The lowest height above terrain along the leg; terrain sampled at least every `step_m`
  // (and at the tile resolution), exact over flat terrain.
  TerrainClearance clearance(const FlightPoint& from, const FlightPoint& to,
                             double step_m = 10.0) const;
  // Landing sites within `radius_m` (horizontal, local frame) of a point, nearest first (ties by
  // index). `open_only` skips closed sites.
  std::vector<SiteDistance> sites_near(Point2 enu, double radius_m, bool open_only = true,
                                       Lookup lookup = Lookup::indexed) const;

  struct Index;  // R*-trees; defined in world.cpp

 private:
  std::shared_ptr<const WorldData> data_;
  std::shared_ptr<const Terrain> terrain_;
  std::shared_ptr<const Index> index_;
  core::LocalFrame frame_;
};

}  // namespace haven::world
