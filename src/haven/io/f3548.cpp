// ASTM F3548-21 operational intents (InterUSS field names; formats.md §4) → volumes reserved for
// other aircraft. Accepted shapes: {"operational_intent": OI}, an OperationalIntent
// {reference, details}, OperationalIntentDetails {volumes, …}, a bare Volume4D, or an array of
// any of these. Nominal and off-nominal volumes are both reserved (the conservative reading).
#include <cmath>

#include <fmt/format.h>

#include "haven/core/located_json.hpp"
#include "haven/io/detail/common.hpp"
#include "haven/io/time.hpp"
#include "haven/io/world_formats.hpp"

namespace haven::io {

using core::JsonReader;
using core::JsonValue;

namespace {

class F3548Reader {
 public:
  F3548Reader(const std::string& file, core::Diagnostics& diags) : r_(file, diags) {}

  void any(const JsonValue& v, world::WorldData& out, int depth) {
    if (v.is_array() && depth < 2) {
      for (const auto& item : v.items) any(item, out, depth + 1);
      return;
    }
    if (!v.is_object()) {
      r_.error(v, "expected an operational intent or a Volume4D object");
      return;
    }
    if (const JsonValue* oi = v.find("operational_intent")) return intent(*oi, out);
    if (v.find("reference") || v.find("details")) return intent(v, out);
    if (v.find("volumes")) return details(v, "", "", out);
    if (v.find("volume")) return volume4d(v, "", "", out);
    r_.error(v, "not an operational intent, OperationalIntentDetails or Volume4D",
             "expected a key \"operational_intent\", \"reference\"/\"details\", \"volumes\" or "
             "\"volume\"");
  }

 private:
  void intent(const JsonValue& oi, world::WorldData& out) {
    const JsonValue* ref = r_.object(oi, "reference", true);
    const JsonValue* det = r_.object(oi, "details", true);
    std::string id, manager;
    if (ref) {
      id = r_.string(*ref, "id", true).value_or("");
      manager = r_.string(*ref, "manager", false).value_or("");
    }
    if (det) details(*det, id, manager, out);
  }

  void details(const JsonValue& d, const std::string& id, const std::string& manager,
               world::WorldData& out) {
    const JsonValue* vols = r_.array(d, "volumes", true);
    const JsonValue* off = r_.array(d, "off_nominal_volumes", false);
    int n = 0;
    for (const JsonValue* list : {vols, off}) {
      if (!list) continue;
      for (const JsonValue& v : list->items) {
        ++n;
        volume4d(v, id.empty() ? "" : fmt::format("{}#{}", id, n), manager, out);
      }
    }
  }

  std::optional<core::LatLon> point(const JsonValue& v) {
    auto lat = r_.number(v, "lat", true);
    auto lng = r_.number(v, "lng", true);
    if (!lat || !lng) return std::nullopt;
    return core::LatLon{*lat, *lng};
  }

  std::optional<core::Altitude> altitude(const JsonValue& v3, std::string_view key) {
    const JsonValue* a = r_.object(v3, key, true);
    if (!a) return std::nullopt;
    auto value = r_.number(*a, "value", true);
    auto reference = r_.string(*a, "reference", true);
    auto units = r_.string(*a, "units", true);
    if (!value || !reference || !units) return std::nullopt;
    if (*reference != "W84") {
      r_.error(
          *a->find("reference"),
          fmt::format("altitude reference \"{}\": ASTM F3548 allows only \"W84\"", *reference));
      return std::nullopt;
    }
    if (*units != "M") {
      r_.error(*a->find("units"),
               fmt::format("altitude units \"{}\": ASTM F3548 allows only \"M\"", *units));
      return std::nullopt;
    }
    return core::Altitude{*value, core::AltitudeReference::ellipsoid};
  }

  std::optional<double> time(const JsonValue& v4, std::string_view key) {
    const JsonValue* t = r_.object(v4, key, false);
    if (!t) return std::nullopt;
    auto value = r_.string(*t, "value", true);
    if (!value) return std::nullopt;
    auto s = parse_rfc3339(*value);
    if (!s) {
      r_.error(*t->find("value"), fmt::format("\"{}\" is not an RFC 3339 time", *value),
               "e.g. \"2025-06-01T10:00:00Z\"");
    }
    return s;
  }

  void volume4d(const JsonValue& v4, const std::string& id, const std::string& manager,
                world::WorldData& out) {
    const JsonValue* v3 = r_.object(v4, "volume", true);
    if (!v3) return;
    world::AirspaceVolume v;
    v.kind = world::VolumeKind::reserved_other;
    v.id = id.empty() ? fmt::format("{}#{}", detail::file_stem(r_.file()), out.volumes.size() + 1)
                      : id;
    v.owner = manager;
    v.name = manager;
    v.source = r_.at(v4);
    const JsonValue* poly = v3->find("outline_polygon");
    const JsonValue* circle = v3->find("outline_circle");
    if ((poly && !poly->is_null()) == (circle && !circle->is_null())) {
      r_.error(*v3, "a Volume3D needs exactly one of outline_polygon and outline_circle");
      return;
    }
    if (poly && !poly->is_null()) {
      const JsonValue* vertices = r_.array(*poly, "vertices", true);
      if (!vertices) return;
      v.footprint.shape = world::Shape::polygon;
      for (const auto& pv : vertices->items) {
        auto p = point(pv);
        if (!p) return;
        v.footprint.ring.push_back(*p);
      }
      if (v.footprint.ring.size() >= 2 && v.footprint.ring.front() == v.footprint.ring.back()) {
        r_.error(*vertices, "the last vertex must not repeat the first (ASTM F3548 Polygon)");
        return;
      }
    } else {
      const JsonValue* center = r_.object(*circle, "center", true);
      const JsonValue* radius = r_.object(*circle, "radius", true);
      if (!center || !radius) return;
      auto c = point(*center);
      auto r = r_.number(*radius, "value", true);
      auto units = r_.string(*radius, "units", true);
      if (!c || !r || !units) return;
      if (*units != "M") {
        r_.error(*radius->find("units"),
                 fmt::format("radius units \"{}\": expected \"M\"", *units));
        return;
      }
      v.footprint.shape = world::Shape::circle;
      v.footprint.center = *c;
      v.footprint.radius_m = *r;
    }
    auto lo = altitude(*v3, "altitude_lower");
    auto hi = altitude(*v3, "altitude_upper");
    if (!lo || !hi) return;
    v.band.lower = *lo;
    v.band.upper = *hi;
    if (auto s = time(v4, "time_start")) v.window.start_s = *s;
    if (auto e = time(v4, "time_end")) v.window.end_s = *e;
    out.volumes.push_back(std::move(v));
  }

  JsonReader r_;
};

}  // namespace

core::Result<world::WorldData> read_f3548(std::string_view text, const std::string& file) {
  auto root = core::parse_located_json(text, file);
  if (!root) return std::unexpected(root.error());
  core::Diagnostics diags;
  world::WorldData out;
  F3548Reader(file, diags).any(*root, out, 0);
  if (diags.has_errors()) return detail::parse_failure(file, std::move(diags));
  return out;
}

}  // namespace haven::io
