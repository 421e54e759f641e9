// GeoJSON FeatureCollections (RFC 7946; formats.md §5; docs/formats/world-geojson.md).
// Positions are [lon, lat(, h)]; each Feature's `properties.kind` says what it is. Altitude
// limits follow ED-269's naming (lowerLimit, upperLimit, uomDimensions, *VerticalReference).
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/located_json.hpp"
#include "haven/io/detail/common.hpp"
#include "haven/io/time.hpp"
#include "haven/io/world_formats.hpp"

namespace haven::io {

using core::JsonReader;
using core::JsonValue;

namespace {

constexpr double kFeet = 0.3048;

class GeoJsonReader {
 public:
  GeoJsonReader(const std::string& file, core::Diagnostics& diags) : r_(file, diags) {}

  void read(const JsonValue& root, world::WorldData& out) {
    auto type = r_.string(root, "type", true);
    if (!type) return;
    if (*type == "Feature") {
      feature(root, out);
      return;
    }
    if (*type != "FeatureCollection") {
      r_.error(*root.find("type"), fmt::format("type \"{}\": expected a FeatureCollection", *type));
      return;
    }
    if (const JsonValue* settings = root.find("haven"); settings && settings->is_object()) {
      world_settings(*settings, out);
    }
    const JsonValue* features = r_.array(root, "features", true);
    if (!features) return;
    for (const JsonValue& f : features->items) feature(f, out);
  }

 private:
  void world_settings(const JsonValue& s, world::WorldData& out) {
    if (auto v = r_.string(s, "name", false)) out.name = *v;
    if (const JsonValue* o = r_.array(s, "origin", false)) {
      if (auto p = position(*o)) out.origin = p->first;
    }
    if (auto v = r_.number(s, "geoidOffset", false)) out.datum.geoid_offset_m = *v;
    if (auto v = r_.number(s, "homeAmsl", false)) out.datum.home_amsl_m = *v;
    if (auto v = r_.number(s, "terrainElevation", false)) out.terrain.flat_elevation_amsl_m = *v;
  }

  // [lon, lat] or [lon, lat, h].
  std::optional<std::pair<core::LatLon, std::optional<double>>> position(const JsonValue& v) {
    if (!v.is_array() || v.items.size() < 2 || v.items.size() > 3) {
      r_.error(v, "a position must be [longitude, latitude] or [longitude, latitude, height]");
      return std::nullopt;
    }
    for (const auto& c : v.items) {
      if (!c.is_number()) {
        r_.error(
            c, fmt::format("a coordinate must be a number, got {}", core::json_type_name(c.type)));
        return std::nullopt;
      }
    }
    std::optional<double> h;
    if (v.items.size() == 3) h = v.items[2].number;
    return std::pair{core::LatLon{v.items[1].number, v.items[0].number}, h};
  }

  std::optional<core::AltitudeReference> reference(const JsonValue& props, std::string_view key,
                                                   core::AltitudeReference fallback) {
    auto s = r_.string(props, key, false);
    if (!s) return fallback;
    auto ref = core::parse_altitude_reference(*s);
    if (!ref) {
      r_.error(*props.find(key), fmt::format("{} \"{}\" is not an altitude reference", key, *s),
               "expected AGL, AMSL, WGS84 (W84) or HOME");
    }
    return ref;
  }

  double unit(const JsonValue& props) {
    auto u = r_.string(props, "uomDimensions", false);
    if (!u || *u == "M" || *u == "m") return 1.0;
    if (*u == "FT" || *u == "ft") return kFeet;
    r_.error(*props.find("uomDimensions"),
             fmt::format("uomDimensions \"{}\": expected M or FT", *u));
    return 1.0;
  }

  world::AltitudeBand band(const JsonValue& props, bool bounded_by_default) {
    world::AltitudeBand b;
    const double k = unit(props);
    auto lo = r_.number(props, "lowerLimit", false);
    auto hi = r_.number(props, "upperLimit", false);
    auto lo_ref = reference(props, "lowerVerticalReference", core::AltitudeReference::agl);
    auto hi_ref =
        reference(props, "upperVerticalReference", lo_ref.value_or(core::AltitudeReference::agl));
    if (lo_ref) b.lower = {lo ? *lo * k : (bounded_by_default ? 0.0 : -world::kInf), *lo_ref};
    if (!lo && !bounded_by_default) b.lower = {-world::kInf, core::AltitudeReference::amsl};
    if (hi_ref) b.upper = {hi ? *hi * k : world::kInf, *hi_ref};
    if (!hi) b.upper = {world::kInf, core::AltitudeReference::amsl};
    return b;
  }

  world::TimeWindow window(const JsonValue& props) {
    world::TimeWindow w;
    auto t = [&](std::string_view key, double& out) {
      const JsonValue* v = props.find(key);
      if (!v || v->is_null()) return;
      if (v->is_number()) {
        out = v->number;
        return;
      }
      if (v->is_string()) {
        if (auto s = parse_rfc3339(v->string)) {
          out = *s;
          return;
        }
      }
      r_.error(*v,
               fmt::format("{} must be an RFC 3339 time such as \"2025-06-01T10:00:00Z\"", key));
    };
    t("timeStart", w.start_s);
    t("timeEnd", w.end_s);
    return w;
  }

  // Polygon (outer ring; holes are refused) or Point + radius (circle).
  std::optional<world::Footprint> footprint(const JsonValue& geometry, const JsonValue& props) {
    auto type = r_.string(geometry, "type", true);
    const JsonValue* coords = r_.array(geometry, "coordinates", true);
    if (!type || !coords) return std::nullopt;
    world::Footprint f;
    if (*type == "Point") {
      auto radius = r_.number(props, "radius", false);
      if (!radius) {
        r_.error(geometry, "a Point area needs a \"radius\" property (metres)");
        return std::nullopt;
      }
      auto p = position(*coords);
      if (!p) return std::nullopt;
      f.shape = world::Shape::circle;
      f.center = p->first;
      f.radius_m = *radius;
      return f;
    }
    if (*type != "Polygon") {
      r_.error(*geometry.find("type"),
               fmt::format("geometry \"{}\": an area must be a Polygon (or a Point with a radius)",
                           *type));
      return std::nullopt;
    }
    if (coords->items.empty()) {
      r_.error(*coords, "a Polygon needs its outer ring");
      return std::nullopt;
    }
    if (coords->items.size() > 1) {
      r_.error(coords->items[1], "polygons with holes are not supported; split the area");
      return std::nullopt;
    }
    const JsonValue& ring = coords->items[0];
    if (!ring.is_array()) {
      r_.error(ring, "a linear ring must be an array of positions");
      return std::nullopt;
    }
    if (ring.items.size() < 4) {
      r_.error(ring, fmt::format("a linear ring needs at least 4 positions (closed), got {}",
                                 ring.items.size()));
      return std::nullopt;
    }
    f.shape = world::Shape::polygon;
    for (const auto& v : ring.items) {
      auto p = position(v);
      if (!p) return std::nullopt;
      f.ring.push_back(p->first);
    }
    if (!(f.ring.front() == f.ring.back())) {
      r_.error(ring, "a linear ring must end where it starts (RFC 7946 §3.1.6)");
      return std::nullopt;
    }
    f.ring.pop_back();
    return f;
  }

  std::string text(const JsonValue& props, std::string_view key, std::string fallback = {}) {
    auto v = r_.string(props, key, false);
    return v ? *v : fallback;
  }

  void feature(const JsonValue& f, world::WorldData& out) {
    auto type = r_.string(f, "type", true);
    if (!type) return;
    if (*type != "Feature") {
      r_.error(*f.find("type"), fmt::format("type \"{}\": expected a Feature", *type));
      return;
    }
    const JsonValue* geometry = r_.member(f, "geometry", true);
    const JsonValue* props = r_.member(f, "properties", true);
    if (!geometry || !props) return;
    if (!props->is_object()) {
      r_.error(*props, "properties must be an object with at least \"kind\"");
      return;
    }
    if (!geometry->is_object()) {
      r_.error(*geometry, "geometry must be an object");
      return;
    }
    std::string kind = text(*props, "kind");
    if (kind.empty()) {
      auto restriction = text(*props, "restriction");
      if (restriction == "PROHIBITED") kind = "no_fly";
    }
    std::string id = text(*props, "id");
    if (id.empty()) {
      if (const JsonValue* fid = f.find("id")) {
        if (fid->is_string())
          id = fid->string;
        else if (fid->is_number())
          id = fmt::format("{}", fid->number);
      }
    }
    const std::string name = text(*props, "name");
    if (id.empty()) id = name;
    const core::SourceLocation where = r_.at(f);
    if (kind == "waypoint")
      return waypoint(*geometry, *props, name.empty() ? id : name, where, out);
    if (kind == "flight_plan") return plan(*geometry, *props, name, where, out);
    if (kind == "landing_site") return site(*geometry, *props, id, name, where, out);
    if (auto vk = world::parse_volume_kind(kind)) {
      auto fp = footprint(*geometry, *props);
      if (!fp) return;
      world::AirspaceVolume v;
      v.id = id.empty() ? fmt::format("volume{}", out.volumes.size() + 1) : id;
      v.name = name;
      v.kind = *vk;
      v.owner = text(*props, "owner");
      v.footprint = std::move(*fp);
      v.band = band(*props, true);
      v.window = window(*props);
      v.source = where;
      out.volumes.push_back(std::move(v));
      return;
    }
    if (kind == "geofence_include" || kind == "geofence_exclude") {
      auto fp = footprint(*geometry, *props);
      if (!fp) return;
      world::Geofence g;
      g.id = id.empty() ? fmt::format("fence{}", out.fences.size() + 1) : id;
      g.name = name;
      g.inclusion = kind == "geofence_include";
      g.footprint = std::move(*fp);
      g.band = band(*props, false);
      g.requires_function = text(*props, "requiresFunction");
      g.source = where;
      out.fences.push_back(std::move(g));
      return;
    }
    if (kind == "obstacle") {
      auto fp = footprint(*geometry, *props);
      if (!fp) return;
      world::Obstacle o;
      o.id = id.empty() ? fmt::format("obstacle{}", out.obstacles.size() + 1) : id;
      o.name = name;
      o.footprint = std::move(*fp);
      const double k = unit(*props);
      auto top = r_.number(*props, "upperLimit", true);
      auto ref = reference(*props, "upperVerticalReference", core::AltitudeReference::agl);
      if (!top || !ref) return;
      o.top = {*top * k, *ref};
      o.source = where;
      out.obstacles.push_back(std::move(o));
      return;
    }
    if (kind == "contingency_route" || kind == "note") return;  // debugging output; ignored
    r_.error(props->find("kind") ? *props->find("kind") : *props,
             kind.empty() ? std::string("the feature has no \"kind\" property")
                          : fmt::format("unknown kind \"{}\"", kind),
             "expected waypoint, flight_plan, landing_site, own_operating, reserved_other, "
             "no_fly, utm_volume, geofence_include, geofence_exclude or obstacle");
  }

  void waypoint(const JsonValue& geometry, const JsonValue& props, const std::string& name,
                const core::SourceLocation& where, world::WorldData& out) {
    auto type = r_.string(geometry, "type", true);
    const JsonValue* coords = r_.array(geometry, "coordinates", true);
    if (!type || !coords) return;
    if (*type != "Point") {
      r_.error(geometry, "a waypoint must be a Point");
      return;
    }
    auto p = position(*coords);
    if (!p) return;
    world::NamedWaypoint w;
    w.name = name;
    w.position = p->first;
    w.source = where;
    auto ref = reference(props, "altitudeReference", core::AltitudeReference::ellipsoid);
    if (!ref) return;
    auto alt = r_.number(props, "altitude", false);
    w.altitude = {alt ? *alt : p->second.value_or(0.0), *ref};
    out.waypoints.push_back(std::move(w));
  }

  void plan(const JsonValue& geometry, const JsonValue& props, const std::string& name,
            const core::SourceLocation& where, world::WorldData& out) {
    auto type = r_.string(geometry, "type", true);
    const JsonValue* coords = r_.array(geometry, "coordinates", true);
    if (!type || !coords) return;
    if (*type != "LineString") {
      r_.error(geometry, "a flight_plan must be a LineString");
      return;
    }
    world::FlightPlan plan;
    plan.name = name.empty() ? fmt::format("plan{}", out.plans.size() + 1) : name;
    plan.source = where;
    if (auto v = r_.number(props, "cruiseSpeed", false)) plan.cruise_speed_mps = *v;
    if (auto v = r_.boolean(props, "allowShortcuts", false)) plan.allow_shortcuts = *v;
    if (const JsonValue* f = r_.array(props, "surveyFunctions", false)) {
      for (const auto& s : f->items) {
        if (s.is_string())
          plan.survey_functions.push_back(s.string);
        else
          r_.error(s, "surveyFunctions must be strings");
      }
    }
    if (const JsonValue* h = r_.array(props, "home", false)) {
      if (auto p = position(*h)) plan.home = p->first;
    }
    if (auto v = r_.number(props, "homeAmsl", false)) plan.home_amsl_m = *v;
    auto default_ref = reference(props, "altitudeReference", core::AltitudeReference::ellipsoid);
    const JsonValue* details = r_.array(props, "waypoints", false);
    if (details && details->items.size() != coords->items.size()) {
      r_.error(*details, fmt::format("waypoints has {} entries for {} positions",
                                     details->items.size(), coords->items.size()));
      details = nullptr;
    }
    for (std::size_t i = 0; i < coords->items.size(); ++i) {
      auto p = position(coords->items[i]);
      if (!p) continue;
      world::PlanWaypoint w;
      w.position = p->first;
      w.source = r_.at(coords->items[i]);
      w.altitude = {p->second.value_or(0.0),
                    default_ref.value_or(core::AltitudeReference::ellipsoid)};
      if (details) {
        const JsonValue& d = details->items[i];
        if (!d.is_object()) {
          r_.error(d, "a waypoints entry must be an object");
          continue;
        }
        w.source = r_.at(d);
        w.name = text(d, "name");
        if (auto v = r_.boolean(d, "byName", false); v && *v) {
          if (w.name.empty()) r_.error(d, "byName needs a name");
          w.has_position = false;
        }
        if (auto ref = reference(d, "altitudeReference", w.altitude.reference))
          w.altitude.reference = *ref;
        if (auto v = r_.number(d, "speed", false)) w.speed_mps = *v;
        if (auto v = r_.number(d, "value", false)) w.value = *v;
        if (auto v = r_.number(d, "hold", false)) w.hold_s = *v;
        if (auto v = r_.string(d, "command", false)) {
          if (*v == "waypoint")
            w.command = world::WaypointCommand::waypoint;
          else if (*v == "takeoff")
            w.command = world::WaypointCommand::takeoff;
          else if (*v == "land")
            w.command = world::WaypointCommand::land;
          else if (*v == "loiter_time")
            w.command = world::WaypointCommand::loiter_time;
          else
            r_.error(*d.find("command"), fmt::format("unknown command \"{}\"", *v),
                     "expected waypoint, takeoff, land or loiter_time");
        }
        if (auto tags = r_.strings(d, "tags", false)) w.tags.insert(tags->begin(), tags->end());
      }
      plan.waypoints.push_back(std::move(w));
    }
    out.plans.push_back(std::move(plan));
  }

  void site(const JsonValue& geometry, const JsonValue& props, const std::string& id,
            const std::string& name, const core::SourceLocation& where, world::WorldData& out) {
    auto type = r_.string(geometry, "type", true);
    const JsonValue* coords = r_.array(geometry, "coordinates", true);
    if (!type || !coords) return;
    if (*type != "Point") {
      r_.error(geometry, "a landing_site must be a Point");
      return;
    }
    auto p = position(*coords);
    if (!p) return;
    world::LandingSite s;
    s.id = id.empty() ? fmt::format("site{}", out.sites.size() + 1) : id;
    s.name = name;
    s.position = p->first;
    s.source = where;
    s.kind = text(props, "siteKind", "helipad");
    if (auto v = r_.number(props, "elevation", false)) s.elevation_amsl_m = *v;
    if (auto v = r_.boolean(props, "open", false)) s.open = *v;
    if (const JsonValue* routes = r_.array(props, "routes", false)) {
      for (const JsonValue& rv : routes->items) {
        world::EmergencyRoute route;
        route.name = text(rv, "name");
        auto ref = reference(rv, "altitudeReference", core::AltitudeReference::agl);
        const JsonValue* pts = r_.array(rv, "coordinates", true);
        if (!pts || !ref) continue;
        for (const auto& pv : pts->items) {
          auto q = position(pv);
          if (!q) continue;
          route.points.push_back({q->first, {q->second.value_or(0.0), *ref}, {0, 0}, 0.0});
        }
        s.routes.push_back(std::move(route));
      }
    }
    out.sites.push_back(std::move(s));
  }

  JsonReader r_;
};

using nlohmann::ordered_json;

ordered_json pos(core::LatLon p) { return ordered_json::array({p.lon_deg, p.lat_deg}); }
ordered_json pos(core::LatLon p, double h) {
  return ordered_json::array({p.lon_deg, p.lat_deg, h});
}

// JSON has no infinity: an unbounded limit is left out.
void put_limit(ordered_json& props, const char* value_key, const char* ref_key,
               const core::Altitude& a) {
  if (std::isfinite(a.value_m)) {
    props[value_key] = a.value_m;
    props[ref_key] = a.reference == core::AltitudeReference::ellipsoid
                         ? std::string("WGS84")
                         : std::string(core::to_string(a.reference));
  }
}

ordered_json geometry(const world::Footprint& f, ordered_json& props) {
  if (f.shape == world::Shape::circle) {
    props["radius"] = f.radius_m;
    return {{"type", "Point"}, {"coordinates", pos(f.center)}};
  }
  ordered_json ring = ordered_json::array();
  for (const auto& p : f.ring) ring.push_back(pos(p));
  if (!f.ring.empty()) ring.push_back(pos(f.ring.front()));
  return {{"type", "Polygon"}, {"coordinates", ordered_json::array({ring})}};
}

ordered_json feature(ordered_json geometry, ordered_json props) {
  return {{"type", "Feature"}, {"geometry", std::move(geometry)}, {"properties", std::move(props)}};
}

std::string command_name(world::WaypointCommand c) {
  switch (c) {
    case world::WaypointCommand::waypoint: return "waypoint";
    case world::WaypointCommand::takeoff: return "takeoff";
    case world::WaypointCommand::land: return "land";
    case world::WaypointCommand::loiter_time: return "loiter_time";
  }
  return "waypoint";
}

std::string ref_name(core::AltitudeReference r) {
  return r == core::AltitudeReference::ellipsoid ? "WGS84" : std::string(core::to_string(r));
}

}  // namespace

core::Result<world::WorldData> read_geojson(std::string_view text, const std::string& file) {
  auto root = core::parse_located_json(text, file);
  if (!root) return std::unexpected(root.error());
  core::Diagnostics diags;
  world::WorldData out;
  if (!root->is_object()) {
    diags.error({file, root->line, root->column}, "GeoJSON must be a JSON object");
  } else {
    GeoJsonReader(file, diags).read(*root, out);
  }
  if (diags.has_errors()) return detail::parse_failure(file, std::move(diags));
  return out;
}

std::string write_geojson(const world::World& w) {
  const world::WorldData& d = w.data();
  ordered_json features = ordered_json::array();
  for (const auto& p : d.waypoints) {
    ordered_json props{{"kind", "waypoint"},
                       {"name", p.name},
                       {"altitude", p.altitude.value_m},
                       {"altitudeReference", ref_name(p.altitude.reference)}};
    features.push_back(feature({{"type", "Point"}, {"coordinates", pos(p.position)}}, props));
  }
  for (const auto& plan : d.plans) {
    ordered_json coords = ordered_json::array(), details = ordered_json::array();
    for (const auto& p : plan.waypoints) {
      coords.push_back(pos(p.position, p.altitude.value_m));
      ordered_json e;
      if (!p.name.empty()) e["name"] = p.name;
      e["altitudeReference"] = ref_name(p.altitude.reference);
      e["command"] = command_name(p.command);
      e["speed"] = p.speed_mps;
      e["value"] = p.value;
      e["hold"] = p.hold_s;
      e["tags"] = std::vector<std::string>(p.tags.begin(), p.tags.end());
      details.push_back(e);
    }
    ordered_json props{{"kind", "flight_plan"},
                       {"name", plan.name},
                       {"cruiseSpeed", plan.cruise_speed_mps},
                       {"allowShortcuts", plan.allow_shortcuts},
                       {"surveyFunctions", plan.survey_functions}};
    if (plan.home) props["home"] = pos(*plan.home);
    if (plan.home_amsl_m) props["homeAmsl"] = *plan.home_amsl_m;
    props["waypoints"] = details;
    features.push_back(feature({{"type", "LineString"}, {"coordinates", coords}}, props));
  }
  for (const auto& s : d.sites) {
    ordered_json props{{"kind", "landing_site"},
                       {"id", s.id},
                       {"name", s.name},
                       {"siteKind", s.kind},
                       {"open", s.open}};
    if (s.elevation_amsl_m) props["elevation"] = *s.elevation_amsl_m;
    ordered_json routes = ordered_json::array();
    for (const auto& r : s.routes) {
      ordered_json pts = ordered_json::array();
      core::AltitudeReference ref = core::AltitudeReference::agl;
      if (!r.points.empty()) ref = r.points.front().altitude.reference;
      for (const auto& p : r.points) pts.push_back(pos(p.position, p.altitude.value_m));
      routes.push_back(
          {{"name", r.name}, {"altitudeReference", ref_name(ref)}, {"coordinates", pts}});
    }
    if (!routes.empty()) props["routes"] = routes;
    features.push_back(feature({{"type", "Point"}, {"coordinates", pos(s.position)}}, props));
  }
  for (const auto& v : d.volumes) {
    ordered_json props{
        {"kind", std::string(world::to_string(v.kind))}, {"id", v.id}, {"name", v.name}};
    if (!v.owner.empty()) props["owner"] = v.owner;
    props["uomDimensions"] = "M";
    put_limit(props, "lowerLimit", "lowerVerticalReference", v.band.lower);
    put_limit(props, "upperLimit", "upperVerticalReference", v.band.upper);
    if (v.kind == world::VolumeKind::no_fly) props["restriction"] = "PROHIBITED";
    if (std::isfinite(v.window.start_s)) props["timeStart"] = format_rfc3339(v.window.start_s);
    if (std::isfinite(v.window.end_s)) props["timeEnd"] = format_rfc3339(v.window.end_s);
    ordered_json g = geometry(v.footprint, props);
    features.push_back(feature(std::move(g), std::move(props)));
  }
  for (const auto& f : d.fences) {
    ordered_json props{{"kind", f.inclusion ? "geofence_include" : "geofence_exclude"},
                       {"id", f.id},
                       {"name", f.name}};
    if (!f.requires_function.empty()) props["requiresFunction"] = f.requires_function;
    props["uomDimensions"] = "M";
    put_limit(props, "lowerLimit", "lowerVerticalReference", f.band.lower);
    put_limit(props, "upperLimit", "upperVerticalReference", f.band.upper);
    ordered_json g = geometry(f.footprint, props);
    features.push_back(feature(std::move(g), std::move(props)));
  }
  for (const auto& o : d.obstacles) {
    ordered_json props{
        {"kind", "obstacle"}, {"id", o.id}, {"name", o.name}, {"uomDimensions", "M"}};
    put_limit(props, "upperLimit", "upperVerticalReference", o.top);
    ordered_json g = geometry(o.footprint, props);
    features.push_back(feature(std::move(g), std::move(props)));
  }
  ordered_json settings;
  settings["name"] = d.name;
  if (d.origin) settings["origin"] = pos(*d.origin);
  settings["geoidOffset"] = d.datum.geoid_offset_m;
  if (d.datum.home_amsl_m) settings["homeAmsl"] = *d.datum.home_amsl_m;
  settings["terrainElevation"] = d.terrain.flat_elevation_amsl_m;
  ordered_json root{{"type", "FeatureCollection"}, {"haven", settings}, {"features", features}};
  return root.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace haven::io
