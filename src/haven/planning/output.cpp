#include "haven/planning/output.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/json.hpp"

namespace haven::planning {

namespace {

using Json = nlohmann::ordered_json;

Json num(double v) {
  if (!std::isfinite(v)) return nullptr;
  // Rounded so that output is stable across compilers' last-digit differences.
  return std::round(v * 1e6) / 1e6;
}

Json deg(double v) {
  if (!std::isfinite(v)) return nullptr;
  return std::round(v * 1e9) / 1e9;
}

void put_position(Json& j, const Position& p, const world::World* world) {
  if (world && std::isfinite(p.east_m) && std::isfinite(p.north_m)) {
    const auto ll = world->to_latlon(world::Point2{p.east_m, p.north_m});
    j["lat"] = deg(ll.lat_deg);
    j["lon"] = deg(ll.lon_deg);
  }
  j["alt_amsl_m"] = num(p.alt_amsl_m);
  j["east_m"] = num(p.east_m);
  j["north_m"] = num(p.north_m);
}

Json step_json(const Step& s, const world::World* world) {
  Json j;
  j["kind"] = std::string(to_string(s.kind));
  j["schema"] = s.schema;
  j["label"] = s.label;
  put_position(j, s.position, world);
  j["alt_agl_m"] = num(s.alt_agl_m);
  j["t_s"] = num(s.t_s);
  j["speed_mps"] = num(s.speed_mps);
  j["soc_fraction"] = num(s.soc_fraction);
  j["soc_pessimistic"] = num(s.soc_pessimistic);
  j["emergency"] = s.emergency;
  j["survey"] = s.survey;
  if (s.kind == StepKind::maneuver) j["maneuver_climb_m"] = num(s.maneuver_climb_m);
  return j;
}

std::string color_of(Verdict v) {
  switch (v) {
    case Verdict::chosen: return "green";
    case Verdict::accepted: return "black";
    case Verdict::pruned: return "blue";
    case Verdict::rejected:
    case Verdict::not_applicable: return "red";
  }
  return "red";
}

std::string escape_dot(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

}  // namespace

std::string plan_to_json(const Decision& d, const world::World* world) {
  const Plan& p = d.plan;
  Json j;
  j["format"] = "haven-plan";
  j["version"] = 1;
  j["status"] = std::string(to_string(d.status));
  j["terminal"] = std::string(to_string(p.terminal));
  j["severity"] = p.severity;
  j["goals_lost"] = p.goals_lost;
  j["diagnoses"] = p.diagnoses;
  j["site"] = p.site;
  j["route"] = p.route;
  j["energy_margin"] = num(p.energy_margin);
  j["duration_s"] = num(p.duration_s);
  j["validated"] = p.validated;
  j["schemas"] = p.schemas;
  Json start;
  put_position(start, p.start, world);
  start["t_s"] = num(p.start_t_s);
  start["soc_fraction"] = num(p.start_soc);
  start["soc_pessimistic"] = num(p.start_soc_pessimistic);
  start["ground_speed_mps"] = num(p.start_ground_speed_mps);
  j["start"] = start;
  Json steps = Json::array();
  for (const auto& s : p.steps) steps.push_back(step_json(s, world));
  j["steps"] = steps;
  j["search"] = {{"expanded", d.trace.expanded},
                 {"trace_nodes", d.trace.nodes.size()},
                 {"max_depth", d.trace.max_depth},
                 {"validator_rejections", d.validator_rejections}};
  return j.dump(2) + "\n";
}

std::string trace_to_json(const Decision& d, const world::World* world) {
  Json j;
  j["format"] = "haven-trace";
  j["version"] = 1;
  j["status"] = std::string(to_string(d.status));
  j["expanded"] = d.trace.expanded;
  j["max_depth"] = d.trace.max_depth;
  j["truncated"] = d.trace.truncated;
  Json nodes = Json::array();
  for (const auto& n : d.trace.nodes) {
    Json o;
    o["id"] = n.id;
    o["parent"] = n.parent;
    o["depth"] = n.depth;
    o["schema"] = n.schema;
    Json args = Json::object();
    for (const auto& [k, v] : n.args) args[k] = v;
    o["args"] = args;
    o["verdict"] = std::string(to_string(n.verdict));
    if (n.rejection) {
      Json r;
      r["check"] = n.rejection->check;
      r["detail"] = n.rejection->detail;
      Json where;
      put_position(where, n.rejection->where, world);
      r["where"] = where;
      r["t_s"] = num(n.rejection->t_s);
      o["rejection"] = r;
    }
    if (!n.route.empty()) {
      Json route = Json::array();
      for (const auto& p : n.route) {
        Json q;
        put_position(q, p, world);
        route.push_back(q);
      }
      o["route"] = route;
    }
    nodes.push_back(o);
  }
  j["nodes"] = nodes;
  return j.dump(2) + "\n";
}

std::string trace_to_dot(const Decision& d) {
  std::string out =
      "digraph search {\n  rankdir=TB;\n  node [shape=box, fontname=\"Helvetica\"];\n";
  for (const auto& n : d.trace.nodes) {
    std::string label = n.schema;
    for (const auto& [k, v] : n.args) label += fmt::format("\n{}={}", k, v);
    if (n.rejection) label += fmt::format("\n{}: {}", n.rejection->check, n.rejection->detail);
    const std::string color = color_of(n.verdict);
    const std::string style = n.verdict == Verdict::chosen           ? "bold"
                              : n.verdict == Verdict::not_applicable ? "dashed"
                                                                     : "solid";
    out += fmt::format("  n{} [label=\"{}\", color={}, fontcolor={}, style={}];\n", n.id,
                       escape_dot(label), color, color, style);
    if (n.id != n.parent) out += fmt::format("  n{} -> n{} [color={}];\n", n.parent, n.id, color);
  }
  out += "}\n";
  return out;
}

std::string routes_to_geojson(const Decision& d, const world::World& world) {
  Json features = Json::array();
  auto line = [&](const std::vector<Position>& pts) {
    Json coords = Json::array();
    for (const auto& p : pts) {
      if (!std::isfinite(p.east_m) || !std::isfinite(p.north_m)) continue;
      const auto ll = world.to_latlon(world::Point2{p.east_m, p.north_m});
      coords.push_back(Json::array({deg(ll.lon_deg), deg(ll.lat_deg), num(p.alt_amsl_m)}));
    }
    return coords;
  };
  for (const auto& n : d.trace.nodes) {
    if (n.route.size() < 2) continue;
    Json f;
    f["type"] = "Feature";
    f["geometry"] = {{"type", "LineString"}, {"coordinates", line(n.route)}};
    Json props;
    props["node"] = n.id;
    props["schema"] = n.schema;
    for (const auto& [k, v] : n.args) props[k] = v;
    props["verdict"] = std::string(to_string(n.verdict));
    props["stroke"] = n.verdict == Verdict::chosen     ? "#00a000"
                      : n.verdict == Verdict::accepted ? "#606060"
                                                       : "#d00000";
    if (n.rejection) {
      props["check"] = n.rejection->check;
      props["reason"] = n.rejection->detail;
    }
    f["properties"] = props;
    features.push_back(f);
  }
  std::vector<Position> plan_pts{d.plan.start};
  for (const auto& s : d.plan.steps) plan_pts.push_back(s.position);
  Json f;
  f["type"] = "Feature";
  f["geometry"] = {{"type", "LineString"}, {"coordinates", line(plan_pts)}};
  f["properties"] = {{"plan", std::string(to_string(d.plan.terminal))},
                     {"verdict", "chosen"},
                     {"stroke", "#00a000"}};
  features.push_back(f);
  Json j;
  j["type"] = "FeatureCollection";
  j["features"] = features;
  return j.dump(1) + "\n";
}

std::string plan_to_text(const Decision& d) {
  const Plan& p = d.plan;
  std::string out = fmt::format("plan: {} ({}), severity {}, schemas", to_string(p.terminal),
                                to_string(d.status), p.severity);
  for (const auto& s : p.schemas) out += " " + s;
  if (!p.site.empty()) out += fmt::format(", site {} via {}", p.site, p.route);
  out += fmt::format(", {:.0f} s, margin {:.3f}, validated {}\n", p.duration_s, p.energy_margin,
                     p.validated ? "yes" : "no");
  for (const auto& s : p.steps)
    out += fmt::format(
        "  {:>6.1f} s  {:<11} {:<4} {:<24} e={:.1f} n={:.1f} agl={:.1f} soc={:.3f}/{:.3f}\n",
        s.t_s - p.start_t_s, to_string(s.kind), s.schema, s.label, s.position.east_m,
        s.position.north_m, s.alt_agl_m, s.soc_fraction, s.soc_pessimistic);
  return out;
}

namespace {

std::optional<Terminal> parse_terminal(const std::string& s) {
  for (auto t :
       {Terminal::mission_complete, Terminal::divert, Terminal::land_now, Terminal::parachute})
    if (to_string(t) == s) return t;
  return std::nullopt;
}

std::optional<StepKind> parse_kind(const std::string& s) {
  for (auto k : {StepKind::go_to, StepKind::maneuver, StepKind::reconfigure, StepKind::land,
                 StepKind::deploy})
    if (to_string(k) == s) return k;
  return std::nullopt;
}

}  // namespace

core::Result<Plan> parse_plan_json(std::string_view text, std::string_view file,
                                   const world::World* world) {
  core::Diagnostics diags;
  const core::SourceLocation whole{std::string(file), 0, 0};
  auto parsed = core::parse_json_document(text, file);
  if (!parsed) return std::unexpected(parsed.error());
  const nlohmann::json j = std::move(*parsed);
  Plan p;
  auto number = [&](const nlohmann::json& o, const char* key, double& out, bool required) {
    if (!o.contains(key)) {
      if (required) diags.error(whole, fmt::format("missing number '{}'", key));
      return;
    }
    if (o[key].is_null()) {
      out = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    if (!o[key].is_number()) {
      diags.error(whole, fmt::format("'{}' must be a number", key));
      return;
    }
    out = o[key].get<double>();
  };
  // Typed optional fields: a field of the wrong type is an error, not an exception (nlohmann's
  // value() throws type_error on a type mismatch).
  auto string_field = [&](const nlohmann::json& o, const char* key) -> std::string {
    if (!o.contains(key)) return {};
    if (!o[key].is_string()) {
      diags.error(whole, fmt::format("'{}' must be a string", key));
      return {};
    }
    return o[key].get<std::string>();
  };
  auto flag = [&](const nlohmann::json& o, const char* key) -> bool {
    if (!o.contains(key)) return false;
    if (!o[key].is_boolean()) {
      diags.error(whole, fmt::format("'{}' must be true or false", key));
      return false;
    }
    return o[key].get<bool>();
  };
  auto position = [&](const nlohmann::json& o, Position& out) {
    if (world && o.contains("lat") && o.contains("lon") && o["lat"].is_number() &&
        o["lon"].is_number()) {
      const auto e = world->to_enu(core::LatLon{o["lat"].get<double>(), o["lon"].get<double>()});
      out.east_m = e.x();
      out.north_m = e.y();
    } else {
      number(o, "east_m", out.east_m, true);
      number(o, "north_m", out.north_m, true);
    }
    number(o, "alt_amsl_m", out.alt_amsl_m, true);
  };
  if (!j.is_object() || !j.contains("format") || j["format"] != "haven-plan") {
    diags.error(whole, "not a haven plan (expected \"format\": \"haven-plan\")");
    return core::fail(core::ErrorKind::parse, fmt::format("{}: not a plan", file), diags);
  }
  if (auto t = parse_terminal(string_field(j, "terminal"))) {
    p.terminal = *t;
  } else {
    diags.error(whole, "'terminal' must be mission_complete, divert, land_now or parachute");
  }
  if (j.contains("severity") && j["severity"].is_number_integer())
    p.severity = j["severity"].get<int>();
  p.site = string_field(j, "site");
  p.route = string_field(j, "route");
  if (j.contains("schemas") && j["schemas"].is_array())
    for (const auto& s : j["schemas"])
      if (s.is_string()) p.schemas.push_back(s.get<std::string>());
  if (!j.contains("start") || !j["start"].is_object()) {
    diags.error(whole, "missing object 'start'");
  } else {
    const auto& s = j["start"];
    position(s, p.start);
    number(s, "t_s", p.start_t_s, true);
    number(s, "soc_fraction", p.start_soc, true);
    p.start_soc_pessimistic = p.start_soc;
    number(s, "soc_pessimistic", p.start_soc_pessimistic, false);
    number(s, "ground_speed_mps", p.start_ground_speed_mps, false);
  }
  if (!j.contains("steps") || !j["steps"].is_array()) {
    diags.error(whole, "missing array 'steps'");
  } else {
    std::size_t i = 0;
    for (const auto& s : j["steps"]) {
      Step st;
      if (!s.is_object()) {
        diags.error(whole, fmt::format("step {} is not an object", i));
        ++i;
        continue;
      }
      if (auto k = parse_kind(string_field(s, "kind"))) {
        st.kind = *k;
      } else {
        diags.error(
            whole,
            fmt::format("step {}: 'kind' must be goto, maneuver, reconfigure, land or deploy", i));
      }
      st.schema = string_field(s, "schema");
      st.label = string_field(s, "label");
      position(s, st.position);
      number(s, "t_s", st.t_s, true);
      number(s, "alt_agl_m", st.alt_agl_m, false);
      number(s, "speed_mps", st.speed_mps, false);
      number(s, "soc_fraction", st.soc_fraction, false);
      number(s, "soc_pessimistic", st.soc_pessimistic, false);
      number(s, "maneuver_climb_m", st.maneuver_climb_m, false);
      st.emergency = flag(s, "emergency");
      st.survey = flag(s, "survey");
      p.steps.push_back(st);
      ++i;
    }
  }
  p.validated = flag(j, "validated");
  if (diags.has_errors())
    return core::fail(core::ErrorKind::parse, fmt::format("{}: invalid plan", file), diags);
  return p;
}

world::FlightPlan plan_to_flight_plan(const Plan& plan, const world::World& world) {
  world::FlightPlan fp;
  fp.name = fmt::format("haven-{}", to_string(plan.terminal));
  if (plan.steps.empty()) return fp;
  for (const auto& s : plan.steps) {
    if (s.kind == StepKind::reconfigure || s.kind == StepKind::deploy) continue;
    world::PlanWaypoint w;
    w.name = "";
    w.position = world.to_latlon(world::Point2{s.position.east_m, s.position.north_m});
    w.altitude = {s.position.alt_amsl_m + (s.kind == StepKind::maneuver ? s.maneuver_climb_m : 0),
                  core::AltitudeReference::amsl};
    w.speed_mps = s.speed_mps;
    if (s.kind == StepKind::maneuver) {
      w.command = world::WaypointCommand::loiter_time;
      w.hold_s = 0;
    } else if (s.kind == StepKind::land) {
      w.command = world::WaypointCommand::land;
    }
    fp.waypoints.push_back(w);
  }
  fp.home = world.to_latlon(world::Point2{plan.start.east_m, plan.start.north_m});
  return fp;
}

}  // namespace haven::planning
