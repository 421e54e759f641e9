// QGroundControl `.plan` (formats.md §1): reader and writer. The reader checks every key QGC's
// own loader requires and reports each missing or mistyped one with its place; the writer emits
// exactly those keys (plus a `haven` object per item and per fence with what QGC has no place
// for: names, tags, goal values, fence requirements — QGC ignores unknown keys).
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/located_json.hpp"
#include "haven/io/detail/common.hpp"
#include "haven/io/world_formats.hpp"

namespace haven::io {

using core::JsonReader;
using core::JsonValue;
using world::WaypointCommand;

namespace {

std::optional<core::AltitudeReference> frame_reference(int frame) {
  switch (frame) {
    case 0:
    case 5: return core::AltitudeReference::amsl;
    case 3:
    case 6: return core::AltitudeReference::above_home;
    case 10:
    case 11: return core::AltitudeReference::agl;
    default: return std::nullopt;
  }
}

bool is_position_command(int command) {
  return command == 16 || command == 17 || command == 18 || command == 19 || command == 21 ||
         command == 22 || command == 31;
}

WaypointCommand to_command(int command) {
  switch (command) {
    case 19: return WaypointCommand::loiter_time;
    case 21: return WaypointCommand::land;
    case 22: return WaypointCommand::takeoff;
    default: return WaypointCommand::waypoint;
  }
}

class PlanReader {
 public:
  PlanReader(const std::string& file, core::Diagnostics& diags) : r_(file, diags) {}

  void read(const JsonValue& root, world::WorldData& out) {
    if (!root.is_object()) {
      r_.error(root, "a .plan file must be a JSON object");
      return;
    }
    if (auto t = r_.string(root, "fileType", true); t && *t != "Plan") {
      r_.error(*root.find("fileType"), fmt::format("fileType is \"{}\", expected \"Plan\"", *t));
    }
    if (auto v = r_.number(root, "version", true); v && *v != 1) {
      r_.error(*root.find("version"),
               fmt::format("plan version {} is not supported (expected 1)", *v));
    }
    r_.string(root, "groundStation", true);
    world::FlightPlan plan;
    plan.name = detail::file_stem(r_.file());
    plan.source = r_.at(root);
    if (const JsonValue* mission = r_.object(root, "mission", true)) read_mission(*mission, plan);
    out.plans.push_back(std::move(plan));
    if (const JsonValue* fence = r_.object(root, "geoFence", true)) read_fence(*fence, out);
    if (const JsonValue* rally = r_.object(root, "rallyPoints", true)) read_rally(*rally, out);
  }

 private:
  std::optional<core::LatLon> latlon(const JsonValue& v, std::string_view what, bool alt_allowed) {
    if (!v.is_array() || v.items.size() < 2 || v.items.size() > (alt_allowed ? 3u : 2u)) {
      r_.error(v, fmt::format("{} must be [lat, lon{}]", what, alt_allowed ? ", alt" : ""));
      return std::nullopt;
    }
    auto lat = r_.as_number(v.items[0], fmt::format("{} latitude", what));
    auto lon = r_.as_number(v.items[1], fmt::format("{} longitude", what));
    if (!lat || !lon) return std::nullopt;
    return core::LatLon{*lat, *lon};
  }

  void read_mission(const JsonValue& m, world::FlightPlan& plan) {
    if (auto v = r_.number(m, "version", true); v && *v != 2) {
      r_.error(*m.find("version"), fmt::format("mission version {} is not supported (expected 2; "
                                               "version 1 is QGC's legacy format)",
                                               *v));
    }
    r_.number(m, "firmwareType", true);
    if (const JsonValue* home = r_.array(m, "plannedHomePosition", true)) {
      if (auto p = latlon(*home, "plannedHomePosition", true)) {
        plan.home = *p;
        if (home->items.size() == 3 && home->items[2].is_number()) {
          plan.home_amsl_m = home->items[2].number;
        } else if (home->items.size() == 3 && !home->items[2].is_null()) {
          r_.error(home->items[2], "the home altitude must be a number or null");
        }
      }
    }
    if (auto s = r_.number(m, "hoverSpeed", false))
      plan.cruise_speed_mps = *s;
    else if (auto c = r_.number(m, "cruiseSpeed", false))
      plan.cruise_speed_mps = *c;
    if (const JsonValue* ext = r_.object(m, "haven", false)) {
      if (auto n = r_.string(*ext, "name", false)) plan.name = *n;
      if (auto a = r_.boolean(*ext, "allow_shortcuts", false)) plan.allow_shortcuts = *a;
      if (auto c = r_.number(*ext, "cruise_speed_mps", false)) plan.cruise_speed_mps = *c;
      if (const JsonValue* f = r_.array(*ext, "survey_functions", false)) {
        for (const auto& item : f->items) {
          if (item.is_string())
            plan.survey_functions.push_back(item.string);
          else
            r_.error(item, "survey_functions must be strings");
        }
      }
    }
    if (const JsonValue* items = r_.array(m, "items", true)) {
      for (const JsonValue& item : items->items) read_item(item, plan, 0);
    }
  }

  void read_item(const JsonValue& item, world::FlightPlan& plan, int depth) {
    auto type = r_.string(item, "type", true);
    if (!type) return;
    if (*type == "ComplexItem") {
      // Survey / corridor / structure scans: take their pre-expanded simple items if present.
      const JsonValue* transect = item.find("TransectStyleComplexItem");
      const JsonValue* expanded =
          transect && transect->is_object() ? transect->find("Items") : nullptr;
      if (depth == 0 && expanded && expanded->is_array()) {
        for (const JsonValue& sub : expanded->items) read_item(sub, plan, depth + 1);
        return;
      }
      r_.error(item,
               "this ComplexItem has no pre-expanded TransectStyleComplexItem.Items; "
               "complex items are not supported",
               "convert the pattern to simple waypoints in QGroundControl first");
      return;
    }
    if (*type != "SimpleItem") {
      r_.error(*item.find("type"), fmt::format("unknown item type \"{}\"", *type),
               "expected SimpleItem or ComplexItem");
      return;
    }
    // Plain values with a "given and in range" flag rather than optionals: g++ 12 at -O3 warns
    // (maybe-uninitialized, a false positive) on an optional<double> read after reset().
    const auto frame_in = r_.number(item, "frame", true);
    const auto command_in = r_.number(item, "command", true);
    double frame_value = frame_in.value_or(0), command_value = command_in.value_or(0);
    bool frame_ok = frame_in.has_value(), command_ok = command_in.has_value();
    r_.boolean(item, "autoContinue", true);
    const JsonValue* params = r_.array(item, "params", true);
    if (params && params->items.size() != 7) {
      r_.error(*params,
               fmt::format("params must have exactly 7 entries, has {}", params->items.size()));
      params = nullptr;
    }
    const bool has_mode = item.find("AltitudeMode") != nullptr;
    const bool has_alt = item.find("Altitude") != nullptr;
    const bool has_terrain = item.find("AMSLAltAboveTerrain") != nullptr;
    if ((has_mode || has_alt || has_terrain) && !(has_mode && has_alt && has_terrain)) {
      r_.error(item, "AltitudeMode, Altitude and AMSLAltAboveTerrain must be given together");
    }
    // MAV_CMD and MAV_FRAME are 16-bit and 8-bit enums: anything else cannot be a command (and
    // must not reach the int conversion below).
    if (command_ok && !(command_value >= 0 && command_value <= 65535)) {
      r_.error(*item.find("command"),
               fmt::format("command {} is not a MAV_CMD (0…65535)", command_value));
      command_ok = false;
    }
    if (frame_ok && !(frame_value >= 0 && frame_value <= 255)) {
      r_.error(*item.find("frame"),
               fmt::format("frame {} is not a MAV_FRAME (0…255)", frame_value));
      frame_ok = false;
    }
    if (!frame_ok || !command_ok || !params) return;
    const int cmd = static_cast<int>(command_value);
    std::array<double, 7> p{};
    for (std::size_t i = 0; i < 7; ++i) {
      auto v = r_.as_number(params->items[i], fmt::format("params[{}]", i), true);
      if (!v) return;
      p[i] = *v;
    }
    if (cmd == 178) {  // DO_CHANGE_SPEED: p2 m/s; −1 no change; −2 default
      if (p[1] > 0)
        speed_mps_ = p[1];
      else if (p[1] == -2)
        speed_mps_ = 0.0;
      return;
    }
    if (!is_position_command(cmd)) return;  // RTL, DO_* … carry no waypoint
    world::PlanWaypoint w;
    w.source = r_.at(item);
    w.command = to_command(cmd);
    if (cmd == 19 || cmd == 16) w.hold_s = std::isnan(p[0]) ? 0.0 : p[0];
    w.position = {p[4], p[5]};
    const auto reference = frame_reference(static_cast<int>(frame_value));
    if (!reference) {
      r_.error(*item.find("frame"),
               fmt::format("frame {} has no altitude reference haven can use", frame_value),
               "use 0 (AMSL), 3 (relative to home) or 10 (terrain)");
      return;
    }
    w.altitude = {p[6], *reference};
    if (has_mode) {
      const JsonValue* mode = item.find("AltitudeMode");
      const JsonValue* alt = item.find("Altitude");
      if (mode && alt && mode->is_number() && mode->number == 3 && alt->is_number()) {
        w.altitude = {alt->number, core::AltitudeReference::agl};  // CalcAboveTerrain
      }
    }
    w.speed_mps = speed_mps_;
    if (const JsonValue* ext = r_.object(item, "haven", false)) {
      if (auto n = r_.string(*ext, "name", false)) w.name = *n;
      if (auto v = r_.number(*ext, "value", false)) w.value = *v;
      if (auto s = r_.number(*ext, "speed_mps", false)) w.speed_mps = *s;
      if (auto tags = r_.strings(*ext, "tags", false)) w.tags.insert(tags->begin(), tags->end());
    }
    plan.waypoints.push_back(std::move(w));
  }

  void fence_ext(const JsonValue& obj, world::Geofence& f) {
    if (const JsonValue* ext = r_.object(obj, "haven", false)) {
      if (auto v = r_.string(*ext, "id", false)) f.id = *v;
      if (auto v = r_.string(*ext, "name", false)) f.name = *v;
      if (auto v = r_.string(*ext, "requires_function", false)) f.requires_function = *v;
    }
  }

  void read_fence(const JsonValue& fence, world::WorldData& out) {
    if (auto v = r_.number(fence, "version", true); v && *v != 2) {
      r_.error(*fence.find("version"),
               fmt::format("geoFence version {} is not supported (expected 2)", *v));
    }
    int n = 0;
    if (const JsonValue* polygons = r_.array(fence, "polygons", true)) {
      for (const JsonValue& pv : polygons->items) {
        world::Geofence f;
        f.id = fmt::format("fence{}", ++n);
        f.source = r_.at(pv);
        auto inclusion = r_.boolean(pv, "inclusion", true);
        const JsonValue* ring = r_.array(pv, "polygon", true);
        if (!inclusion || !ring) continue;
        f.inclusion = *inclusion;
        f.footprint.shape = world::Shape::polygon;
        bool ok = true;
        for (const JsonValue& v : ring->items) {
          if (auto p = latlon(v, "a fence vertex", false))
            f.footprint.ring.push_back(*p);
          else
            ok = false;
        }
        fence_ext(pv, f);
        if (ok) out.fences.push_back(std::move(f));
      }
    }
    if (const JsonValue* circles = r_.array(fence, "circles", true)) {
      for (const JsonValue& cv : circles->items) {
        world::Geofence f;
        f.id = fmt::format("fence{}", ++n);
        f.source = r_.at(cv);
        auto inclusion = r_.boolean(cv, "inclusion", true);
        const JsonValue* circle = r_.object(cv, "circle", true);
        if (!inclusion || !circle) continue;
        f.inclusion = *inclusion;
        f.footprint.shape = world::Shape::circle;
        const JsonValue* center = r_.array(*circle, "center", true);
        auto radius = r_.number(*circle, "radius", true);
        if (!center || !radius) continue;
        auto c = latlon(*center, "circle center", false);
        if (!c) continue;
        f.footprint.center = *c;
        f.footprint.radius_m = *radius;
        fence_ext(cv, f);
        out.fences.push_back(std::move(f));
      }
    }
  }

  void read_rally(const JsonValue& rally, world::WorldData& out) {
    if (auto v = r_.number(rally, "version", true); v && *v != 2) {
      r_.error(*rally.find("version"),
               fmt::format("rallyPoints version {} is not supported (expected 2)", *v));
    }
    const JsonValue* points = r_.array(rally, "points", true);
    if (!points) return;
    int n = 0;
    for (const JsonValue& pv : points->items) {
      ++n;
      if (!pv.is_array() || pv.items.size() != 3) {
        r_.error(pv, "a rally point must be [lat, lon, alt]");
        continue;
      }
      auto p = latlon(world_pair(pv), "a rally point", false);
      if (!p) continue;
      world::LandingSite s;
      s.id = fmt::format("rally{}", n);
      s.name = s.id;
      s.kind = "rally";
      s.position = *p;
      s.source = r_.at(pv);
      out.sites.push_back(std::move(s));
    }
  }

  static JsonValue world_pair(const JsonValue& v) {
    JsonValue copy = v;
    copy.items.resize(2);
    return copy;
  }

  JsonReader r_;
  double speed_mps_ = 0.0;
};

}  // namespace

core::Result<world::WorldData> read_qgc_plan(std::string_view text, const std::string& file) {
  auto root = core::parse_located_json(text, file);
  if (!root) return std::unexpected(root.error());
  core::Diagnostics diags;
  world::WorldData out;
  PlanReader(file, diags).read(*root, out);
  if (diags.has_errors()) return detail::parse_failure(file, std::move(diags));
  return out;
}

namespace {

struct FrameChoice {
  int frame;
  int altitude_mode;
  double value_m;
};

core::Result<FrameChoice> frame_for(const world::World& w, const world::PlanWaypoint& p) {
  switch (p.altitude.reference) {
    case core::AltitudeReference::above_home: return FrameChoice{3, 1, p.altitude.value_m};
    case core::AltitudeReference::amsl: return FrameChoice{0, 2, p.altitude.value_m};
    case core::AltitudeReference::agl: return FrameChoice{10, 4, p.altitude.value_m};
    case core::AltitudeReference::ellipsoid: {
      // MAVLink has no ellipsoid frame: write AMSL through the world's geoid offset.
      auto amsl = core::to_amsl(p.altitude, w.data().datum);
      if (!amsl) return std::unexpected(amsl.error());
      return FrameChoice{0, 2, amsl->m};
    }
  }
  return core::fail(core::ErrorKind::internal, "unknown altitude reference");
}

}  // namespace

core::Result<std::string> write_qgc_plan(const world::World& w, const world::FlightPlan& plan) {
  using nlohmann::ordered_json;
  ordered_json items = ordered_json::array();
  int seq = 0;
  double speed = 0.0;
  for (const auto& p : plan.waypoints) {
    if (p.speed_mps != speed) {
      ordered_json change;
      change["type"] = "SimpleItem";
      change["command"] = 178;
      change["frame"] = 2;
      change["autoContinue"] = true;
      change["doJumpId"] = ++seq;
      change["params"] =
          ordered_json::array({1, p.speed_mps > 0 ? p.speed_mps : -2.0, -1, 0, 0, 0, 0});
      items.push_back(change);
      speed = p.speed_mps;
    }
    auto frame = frame_for(w, p);
    if (!frame) return std::unexpected(frame.error());
    ordered_json item;
    item["type"] = "SimpleItem";
    item["command"] = static_cast<int>(p.command);
    item["frame"] = frame->frame;
    item["autoContinue"] = true;
    item["doJumpId"] = ++seq;
    const double p1 =
        (p.command == WaypointCommand::waypoint || p.command == WaypointCommand::loiter_time)
            ? p.hold_s
            : 0.0;
    item["params"] = ordered_json::array(
        {p1, 0, 0, nullptr, p.position.lat_deg, p.position.lon_deg, frame->value_m});
    item["AltitudeMode"] = frame->altitude_mode;
    item["Altitude"] = frame->value_m;
    item["AMSLAltAboveTerrain"] = nullptr;
    ordered_json ext;
    if (!p.name.empty()) ext["name"] = p.name;
    if (!p.tags.empty())
      ext["tags"] = ordered_json(std::vector<std::string>(p.tags.begin(), p.tags.end()));
    ext["value"] = p.value;
    item["haven"] = ext;
    items.push_back(item);
  }
  const core::LatLon home = plan.home.value_or(w.frame().origin());
  const double home_amsl =
      plan.home_amsl_m.value_or(w.data().datum.home_amsl_m.value_or(w.terrain_amsl_m(home)));
  ordered_json mission;
  mission["version"] = 2;
  mission["firmwareType"] = 3;
  mission["vehicleType"] = 2;
  mission["cruiseSpeed"] = plan.cruise_speed_mps;
  mission["hoverSpeed"] = plan.cruise_speed_mps;
  mission["globalPlanAltitudeMode"] = 1;
  mission["plannedHomePosition"] = ordered_json::array({home.lat_deg, home.lon_deg, home_amsl});
  mission["items"] = items;
  ordered_json ext;
  ext["name"] = plan.name;
  ext["allow_shortcuts"] = plan.allow_shortcuts;
  ext["cruise_speed_mps"] = plan.cruise_speed_mps;
  ext["survey_functions"] = plan.survey_functions;
  mission["haven"] = ext;

  ordered_json polygons = ordered_json::array(), circles = ordered_json::array();
  for (const auto& f : w.fences()) {
    ordered_json fx;
    fx["id"] = f.id;
    if (!f.name.empty()) fx["name"] = f.name;
    if (!f.requires_function.empty()) fx["requires_function"] = f.requires_function;
    if (f.footprint.shape == world::Shape::polygon) {
      ordered_json ring = ordered_json::array();
      for (const auto& v : f.footprint.ring) ring.push_back({v.lat_deg, v.lon_deg});
      polygons.push_back(
          {{"version", 1}, {"inclusion", f.inclusion}, {"polygon", ring}, {"haven", fx}});
    } else {
      circles.push_back({{"version", 1},
                         {"inclusion", f.inclusion},
                         {"circle",
                          {{"center", {f.footprint.center.lat_deg, f.footprint.center.lon_deg}},
                           {"radius", f.footprint.radius_m}}},
                         {"haven", fx}});
    }
  }
  ordered_json rally = ordered_json::array();
  for (const auto& s : w.sites()) {
    rally.push_back({s.position.lat_deg, s.position.lon_deg, s.ground_amsl_m - home_amsl});
  }
  ordered_json root;
  root["fileType"] = "Plan";
  root["version"] = 1;
  root["groundStation"] = "haven";
  root["mission"] = mission;
  root["geoFence"] = {{"version", 2}, {"circles", circles}, {"polygons", polygons}};
  root["rallyPoints"] = {{"version", 2}, {"points", rally}};
  return root.dump(4, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace haven::io
