#pragma once
// Small inputs shared by the report's tests (header only: not part of the library).
#include <memory>
#include <string>
#include <vector>

#include "haven/planning/plan.hpp"
#include "haven/report/svg.hpp"
#include "haven/world/world.hpp"

namespace haven::report::test {

// A tiny reader of the markup this module writes (std::regex trips g++ 12's -Wmaybe-uninitialized
// under the sanitizers): every `<tag …>` with its attributes and, unless self-closed, its inner
// text up to `</tag>`.
struct Element {
  std::string open;  // from the tag name to the closing '>'
  std::string body;
};

inline std::vector<Element> elements(const std::string& markup, const std::string& tag) {
  std::vector<Element> out;
  const std::string start = "<" + tag + " ", end = "</" + tag + ">";
  for (auto at = markup.find(start); at != std::string::npos; at = markup.find(start, at + 1)) {
    const auto close = markup.find('>', at);
    if (close == std::string::npos) break;
    Element e;
    e.open = markup.substr(at + 1, close - at - 1);
    if (e.open.empty() || e.open.back() != '/') {
      const auto stop = markup.find(end, close);
      e.body = markup.substr(close + 1, stop == std::string::npos ? 0 : stop - close - 1);
    }
    out.push_back(std::move(e));
  }
  return out;
}

// The value of attribute `name` ("" when absent).
inline std::string attribute(const std::string& open, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const auto at = open.find(key);
  if (at == std::string::npos) return {};
  const auto from = at + key.size();
  return open.substr(from, open.find('"', from) - from);
}

inline double number(const std::string& open, const std::string& name) {
  return std::stod(attribute(open, name));
}

// "x,y x,y …" → points.
inline std::vector<Point2> parse_points(const std::string& list) {
  std::vector<Point2> out;
  std::size_t at = 0;
  while (at < list.size()) {
    const auto comma = list.find(',', at);
    if (comma == std::string::npos) break;
    auto space = list.find(' ', comma);
    if (space == std::string::npos) space = list.size();
    out.push_back({std::stod(list.substr(at, comma - at)),
                   std::stod(list.substr(comma + 1, space - comma - 1))});
    at = space + 1;
  }
  return out;
}

// The text of the element's <title>, "" without one.
inline std::string title_of(const Element& e) {
  const auto at = e.body.find("<title>");
  if (at == std::string::npos) return {};
  const auto stop = e.body.find("</title>", at);
  return e.body.substr(at + 7, stop - at - 7);
}

inline std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

inline world::Footprint square(const core::LocalFrame& f, double x0, double y0, double x1,
                               double y1) {
  world::Footprint fp;
  fp.ring = {f.to_latlon(x0, y0), f.to_latlon(x1, y0), f.to_latlon(x1, y1), f.to_latlon(x0, y1)};
  return fp;
}

// Own volume 100 × 100 m at the origin, another's 200 × 100 m east of it, a keep-out fence to
// the south, an open pad EAST and a closed pad SOUTH.
inline std::shared_ptr<const world::World> tiny_world() {
  world::WorldData d;
  d.origin = core::LatLon{37.41, -122.06};
  d.terrain.flat_elevation_amsl_m = 10.0;
  d.datum.home_amsl_m = 10.0;
  const core::LocalFrame f(*d.origin);
  world::AirspaceVolume own;
  own.id = "v1";
  own.name = "own";
  own.kind = world::VolumeKind::own_operating;
  own.footprint = square(f, 0, 0, 100, 100);
  own.band.lower = {0, core::AltitudeReference::amsl};
  own.band.upper = {100, core::AltitudeReference::amsl};
  d.volumes.push_back(own);
  world::AirspaceVolume other = own;
  other.id = "v2";
  other.name = "UAS <2>";
  other.kind = world::VolumeKind::reserved_other;
  other.footprint = square(f, 200, 0, 400, 100);
  d.volumes.push_back(other);
  world::Geofence fence;
  fence.id = "south-fence";
  fence.footprint = square(f, 0, -60, 100, -40);
  fence.requires_function = "precision_altitude";
  d.fences.push_back(fence);
  world::LandingSite east;
  east.id = "EAST";
  east.position = f.to_latlon(420, 60);
  d.sites.push_back(east);
  world::LandingSite south = east;
  south.id = "SOUTH";
  south.open = false;
  south.position = f.to_latlon(50, -100);
  d.sites.push_back(south);
  auto w = world::World::build(std::move(d));
  if (!w) return nullptr;
  return std::make_shared<const world::World>(std::move(*w));
}

// A root, a reconfiguration that does not apply, a divert to NW rejected on its route and a
// divert to EAST chosen.
inline planning::Decision decision_with_routes() {
  planning::Decision d;
  using planning::Verdict;
  planning::TraceNode root;
  root.schema = "root";
  root.verdict = Verdict::accepted;
  d.trace.nodes.push_back(root);
  planning::TraceNode rc;
  rc.id = 1;
  rc.depth = 1;
  rc.schema = "RC";
  rc.verdict = Verdict::not_applicable;
  rc.rejection = planning::Rejection{"no_recovery", "no second LIDAR", {}, 130};
  d.trace.nodes.push_back(rc);
  planning::TraceNode nw;
  nw.id = 2;
  nw.depth = 1;
  nw.schema = "DA";
  nw.args = {{"site", "NW"}, {"route", "NW-direct"}};
  nw.verdict = Verdict::rejected;
  nw.rejection = planning::Rejection{"reserved_volume", "crosses UAS <2>", {250, 50, 20}, 150};
  nw.route = {{50, 50, 14}, {250, 50, 20}, {300, 150, 20}};
  d.trace.nodes.push_back(nw);
  planning::TraceNode east;
  east.id = 3;
  east.depth = 1;
  east.schema = "DA";
  east.args = {{"site", "EAST"}, {"route", "EAST-1"}};
  east.verdict = Verdict::chosen;
  east.route = {{50, 50, 14}, {150, 150, 25}, {420, 60, 10}};
  d.trace.nodes.push_back(east);
  d.plan.terminal = planning::Terminal::divert;
  d.plan.site = "EAST";
  d.plan.route = "EAST-1";
  d.plan.schemas = {"DA"};
  d.status = planning::SearchStatus::found;
  d.trace.expanded = 3;
  d.trace.max_depth = 1;
  return d;
}

}  // namespace haven::report::test
