// `haven world …`: import, show, export and query the on-board world database
// (docs/cli/world.md).
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "haven/core/did_you_mean.hpp"
#include "haven/io/time.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/world/db.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string db;
  std::vector<std::string> files;
  std::string as;
  bool json = false;
  std::string geojson_out;
  std::string plan_out;
  std::string wpl_out;
  std::string plan_name;
  std::string at;
  std::string near;
  double radius_m = 0.0;
};

core::Error usage(std::string message) {
  return core::Error{core::ErrorKind::usage, std::move(message), {}};
}

// An existing database (show/export/query must not create one by accident).
core::Result<world::Database> open_existing(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return core::fail(core::ErrorKind::unreadable, fmt::format("{}: no such database", path));
  }
  return world::Database::open(path);
}

int run_import(const Options& o) {
  std::optional<io::SourceKind> kind;
  if (!o.as.empty()) {
    kind = io::parse_source_kind(o.as);
    if (!kind || *kind == io::SourceKind::sqlite) {
      static const std::vector<std::string> kKinds{"plan", "wpl", "geojson", "f3548", "srtm"};
      return report(
          usage(fmt::format("--as {}: unknown kind; expected plan, wpl, geojson, f3548 "
                            "or srtm {}",
                            o.as, core::did_you_mean(o.as, kKinds))));
    }
  }
  // Read every file first (all problems of all files at once), then one transaction.
  world::WorldData all;
  core::Diagnostics problems;
  std::optional<core::ErrorKind> worst;
  for (const auto& file : o.files) {
    core::Result<world::WorldData> data = io::read_world_source(file, kind);
    if (!data) {
      if (!worst || data.error().kind != core::ErrorKind::invalid) worst = data.error().kind;
      if (data.error().details.empty())
        problems.error({file, 0, 0}, data.error().message);
      else
        problems.append(data.error().details);
      continue;
    }
    world::merge(all, std::move(*data));
  }
  if (worst) {
    return report(core::Error{*worst,
                              fmt::format("nothing imported: {} problem{}", problems.error_count(),
                                          problems.error_count() == 1 ? "" : "s"),
                              std::move(problems)});
  }
  auto db = world::Database::open(o.db);
  if (!db) return report(db.error());
  if (auto ok = db->import(all); !ok) {
    core::Error e = ok.error();
    e.message = "nothing imported: " + e.message;
    return report(e);
  }
  fmt::print(
      "{}: imported {} waypoints, {} plans, {} landing sites, {} volumes, {} geofences, "
      "{} obstacles, {} terrain tiles\n",
      o.db, all.waypoints.size(), all.plans.size(), all.sites.size(), all.volumes.size(),
      all.fences.size(), all.obstacles.size(), all.terrain.tiles.size());
  return 0;
}

std::string limit_text(const core::Altitude& a) {
  if (std::isinf(a.value_m)) return a.value_m > 0 ? "unlimited" : "-";
  return fmt::format("{:g} m {}", a.value_m, core::to_string(a.reference));
}

nlohmann::ordered_json limit_json(const core::Altitude& a, double amsl) {
  nlohmann::ordered_json j;
  if (std::isfinite(a.value_m)) {
    j["value_m"] = a.value_m;
    j["reference"] = std::string(core::to_string(a.reference));
    j["amsl_m"] = amsl;
  } else {
    j = nullptr;
  }
  return j;
}

nlohmann::ordered_json time_json(double t) {
  if (!std::isfinite(t)) return nullptr;
  return io::format_rfc3339(t);
}

std::string shape_text(const world::Footprint& f) {
  if (f.shape == world::Shape::circle) return fmt::format("circle r={:g} m", f.radius_m);
  return fmt::format("polygon {} vertices", f.ring.size());
}

int run_show(const Options& o) {
  auto db = open_existing(o.db);
  if (!db) return report(db.error());
  auto w = db->load();
  if (!w) return report(w.error());
  const auto& d = w->data();
  if (o.json) {
    using nlohmann::ordered_json;
    ordered_json j;
    j["name"] = d.name;
    j["schema_version"] = db->schema_version();
    j["origin"] = {w->frame().origin().lat_deg, w->frame().origin().lon_deg};
    j["geoid_offset_m"] = d.datum.geoid_offset_m;
    j["home_amsl_m"] =
        d.datum.home_amsl_m ? ordered_json(*d.datum.home_amsl_m) : ordered_json(nullptr);
    j["terrain"] = {{"flat_elevation_amsl_m", d.terrain.flat_elevation_amsl_m},
                    {"tiles", ordered_json::array()}};
    for (const auto& t : d.terrain.tiles) j["terrain"]["tiles"].push_back(t.name());
    j["waypoints"] = ordered_json::array();
    for (const auto& p : d.waypoints) {
      j["waypoints"].push_back({{"name", p.name},
                                {"lat", p.position.lat_deg},
                                {"lon", p.position.lon_deg},
                                {"alt_amsl_m", p.alt_amsl_m}});
    }
    j["plans"] = ordered_json::array();
    for (const auto& p : d.plans) {
      ordered_json wps = ordered_json::array();
      for (const auto& x : p.waypoints) {
        wps.push_back({{"name", x.name},
                       {"lat", x.position.lat_deg},
                       {"lon", x.position.lon_deg},
                       {"alt_amsl_m", x.alt_amsl_m},
                       {"speed_mps", x.speed_mps},
                       {"tags", std::vector<std::string>(x.tags.begin(), x.tags.end())},
                       {"value", x.value}});
      }
      j["plans"].push_back({{"name", p.name},
                            {"cruise_speed_mps", p.cruise_speed_mps},
                            {"allow_shortcuts", p.allow_shortcuts},
                            {"survey_functions", p.survey_functions},
                            {"waypoints", wps}});
    }
    j["landing_sites"] = ordered_json::array();
    for (const auto& s : d.sites) {
      j["landing_sites"].push_back({{"id", s.id},
                                    {"name", s.name},
                                    {"kind", s.kind},
                                    {"lat", s.position.lat_deg},
                                    {"lon", s.position.lon_deg},
                                    {"ground_amsl_m", s.ground_amsl_m},
                                    {"open", s.open},
                                    {"routes", s.routes.size()}});
    }
    j["volumes"] = ordered_json::array();
    for (const auto& v : d.volumes) {
      j["volumes"].push_back(
          {{"id", v.id},
           {"name", v.name},
           {"kind", std::string(world::to_string(v.kind))},
           {"owner", v.owner},
           {"shape", v.footprint.shape == world::Shape::circle ? "circle" : "polygon"},
           {"lower", limit_json(v.band.lower, v.band.lower_amsl_m)},
           {"upper", limit_json(v.band.upper, v.band.upper_amsl_m)},
           {"time_start", time_json(v.window.start_s)},
           {"time_end", time_json(v.window.end_s)}});
    }
    j["geofences"] = ordered_json::array();
    for (const auto& f : d.fences) {
      j["geofences"].push_back(
          {{"id", f.id},
           {"name", f.name},
           {"inclusion", f.inclusion},
           {"requires_function", f.requires_function},
           {"shape", f.footprint.shape == world::Shape::circle ? "circle" : "polygon"}});
    }
    j["obstacles"] = ordered_json::array();
    for (const auto& x : d.obstacles) {
      j["obstacles"].push_back({{"id", x.id}, {"name", x.name}, {"top_amsl_m", x.top_amsl_m}});
    }
    fmt::print("{}\n", j.dump(2));
    return 0;
  }
  fmt::print("world '{}' ({}, schema {}): origin {:.7f}, {:.7f}; geoid offset {:g} m; terrain {}\n",
             d.name, o.db, db->schema_version(), w->frame().origin().lat_deg,
             w->frame().origin().lon_deg, d.datum.geoid_offset_m,
             d.terrain.tiles.empty()
                 ? fmt::format("flat at {:g} m AMSL", d.terrain.flat_elevation_amsl_m)
                 : fmt::format("{} SRTM tile(s)", d.terrain.tiles.size()));
  fmt::print("{} named waypoints\n", d.waypoints.size());
  for (const auto& p : d.plans) {
    fmt::print("plan '{}': {} waypoints, cruise {:g} m/s, shortcuts {}\n", p.name,
               p.waypoints.size(), p.cruise_speed_mps, p.allow_shortcuts ? "allowed" : "forbidden");
  }
  for (const auto& s : d.sites) {
    fmt::print(
        "landing site {} ({}, {}): {:.7f}, {:.7f}, ground {:g} m AMSL, {} stored route(s){}\n",
        s.id, s.name, s.kind, s.position.lat_deg, s.position.lon_deg, s.ground_amsl_m,
        s.routes.size(), s.open ? "" : ", CLOSED");
  }
  for (const auto& v : d.volumes) {
    fmt::print("volume {} [{}] {}{}: {} .. {}, {}{}\n", v.id, world::to_string(v.kind),
               v.name.empty() ? "" : v.name, v.owner.empty() ? "" : " (" + v.owner + ")",
               limit_text(v.band.lower), limit_text(v.band.upper), shape_text(v.footprint),
               std::isfinite(v.window.start_s) || std::isfinite(v.window.end_s)
                   ? fmt::format(", {} .. {}", io::format_rfc3339(v.window.start_s),
                                 io::format_rfc3339(v.window.end_s))
                   : "");
  }
  for (const auto& f : d.fences) {
    fmt::print("geofence {} [{}] {}: {}{}\n", f.id, f.inclusion ? "keep in" : "keep out", f.name,
               shape_text(f.footprint),
               f.requires_function.empty() ? "" : ", crossing needs " + f.requires_function);
  }
  for (const auto& x : d.obstacles) {
    fmt::print("obstacle {} {}: top {:g} m AMSL, {}\n", x.id, x.name, x.top_amsl_m,
               shape_text(x.footprint));
  }
  return 0;
}

int run_export(const Options& o) {
  if (o.geojson_out.empty() && o.plan_out.empty() && o.wpl_out.empty()) {
    return report(usage("world export: give --geojson, --plan or --wpl"));
  }
  auto db = open_existing(o.db);
  if (!db) return report(db.error());
  auto w = db->load();
  if (!w) return report(w.error());
  // Compute every output before writing any.
  std::vector<std::pair<std::string, std::string>> outputs;
  if (!o.geojson_out.empty()) outputs.emplace_back(o.geojson_out, io::write_geojson(*w));
  if (!o.plan_out.empty() || !o.wpl_out.empty()) {
    const world::FlightPlan* plan = w->find_plan(o.plan_name);
    if (!plan) {
      std::vector<std::string> names;
      for (const auto& p : w->plans()) names.push_back(p.name);
      return report(usage(o.plan_name.empty()
                              ? std::string("the world has no flight plan to export")
                              : fmt::format("no flight plan '{}' {}", o.plan_name,
                                            core::did_you_mean(o.plan_name, names))));
    }
    if (!o.plan_out.empty()) {
      auto text = io::write_qgc_plan(*w, *plan);
      if (!text) return report(text.error());
      outputs.emplace_back(o.plan_out, std::move(*text));
    }
    if (!o.wpl_out.empty()) {
      auto text = io::write_wpl(*w, *plan);
      if (!text) return report(text.error());
      outputs.emplace_back(o.wpl_out, std::move(*text));
    }
  }
  for (const auto& [path, content] : outputs) {
    if (int rc = write_output(path, content); rc != 0) return rc;
  }
  return 0;
}

std::optional<std::vector<double>> numbers(const std::string& text, std::size_t min,
                                           std::size_t max, std::string* last_raw = nullptr) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string part = text.substr(start, comma - start);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (r.ec != std::errc{} || r.ptr != part.data() + part.size() || part.empty()) {
      if (last_raw && out.size() + 1 == max && comma == text.size()) {
        *last_raw = part;  // the time may be RFC 3339
        return out;
      }
      return std::nullopt;
    }
    out.push_back(v);
    start = comma + 1;
  }
  if (out.size() < min || out.size() > max) return std::nullopt;
  return out;
}

int run_query(const Options& o) {
  if (o.at.empty() == o.near.empty()) {
    return report(
        usage("world query: give exactly one of --at LAT,LON,ALT[,T] and --near LAT,LON"));
  }
  auto db = open_existing(o.db);
  if (!db) return report(db.error());
  auto w = db->load();
  if (!w) return report(w.error());
  using nlohmann::ordered_json;
  if (!o.at.empty()) {
    std::string time_text;
    auto v = numbers(o.at, 3, 4, &time_text);
    if (!v || v->size() < 3) {
      return report(
          usage(fmt::format("--at {}: expected LAT,LON,ALT[,T] (ALT in m AMSL; T in "
                            "UTC seconds or RFC 3339)",
                            o.at)));
    }
    double t = 0.0;
    if (v->size() == 4) t = (*v)[3];
    if (!time_text.empty()) {
      auto parsed = io::parse_rfc3339(time_text);
      if (!parsed) return report(usage(fmt::format("--at: time '{}' is not RFC 3339", time_text)));
      t = *parsed;
    }
    const core::LatLon p{(*v)[0], (*v)[1]};
    if (!core::is_valid(p)) return report(usage("--at: latitude/longitude out of range"));
    const world::FlightPoint fp{w->to_enu(p), (*v)[2], t};
    const auto inside = w->volumes_at(fp);
    const double ground = w->terrain_amsl_m(p);
    std::vector<std::string> outside_fences;
    std::vector<std::string> inside_fences;
    for (const auto& c : w->fences_crossed(fp, fp)) {
      const auto& f = w->fences()[c.index];
      (f.inclusion ? outside_fences : inside_fences).push_back(f.id);
    }
    if (o.json) {
      ordered_json j;
      j["lat"] = p.lat_deg;
      j["lon"] = p.lon_deg;
      j["alt_amsl_m"] = (*v)[2];
      j["t_s"] = t;
      j["terrain_amsl_m"] = ground;
      j["alt_agl_m"] = (*v)[2] - ground;
      j["volumes"] = ordered_json::array();
      for (std::size_t i : inside) {
        j["volumes"].push_back({{"id", w->volumes()[i].id},
                                {"kind", std::string(world::to_string(w->volumes()[i].kind))}});
      }
      j["inside_exclusion_fences"] = inside_fences;
      j["outside_inclusion_fences"] = outside_fences;
      fmt::print("{}\n", j.dump(2));
      return 0;
    }
    fmt::print("{:.7f}, {:.7f} at {:g} m AMSL ({:g} m AGL), t = {:g} s\n", p.lat_deg, p.lon_deg,
               (*v)[2], (*v)[2] - ground, t);
    if (inside.empty()) fmt::print("in no volume\n");
    for (std::size_t i : inside) {
      fmt::print("in volume {} [{}]\n", w->volumes()[i].id, world::to_string(w->volumes()[i].kind));
    }
    for (const auto& id : inside_fences) fmt::print("inside exclusion fence {}\n", id);
    for (const auto& id : outside_fences) fmt::print("outside inclusion fence {}\n", id);
    return 0;
  }
  auto v = numbers(o.near, 2, 2);
  if (!v) return report(usage(fmt::format("--near {}: expected LAT,LON", o.near)));
  const core::LatLon p{(*v)[0], (*v)[1]};
  if (!core::is_valid(p)) return report(usage("--near: latitude/longitude out of range"));
  if (!(o.radius_m >= 0)) return report(usage("--radius must be ≥ 0 m"));
  const auto sites = w->sites_near(w->to_enu(p), o.radius_m, false);
  if (o.json) {
    ordered_json j = ordered_json::array();
    for (const auto& s : sites) {
      const auto& site = w->sites()[s.index];
      j.push_back({{"id", site.id},
                   {"name", site.name},
                   {"kind", site.kind},
                   {"distance_m", std::round(s.distance_m * 1000) / 1000},
                   {"open", site.open}});
    }
    fmt::print("{}\n", j.dump(2));
    return 0;
  }
  if (sites.empty()) fmt::print("no landing site within {:g} m\n", o.radius_m);
  for (const auto& s : sites) {
    const auto& site = w->sites()[s.index];
    fmt::print("{} ({}) {:.1f} m{}\n", site.id, site.kind, s.distance_m,
               site.open ? "" : " CLOSED");
  }
  return 0;
}

const bool kRegistered = register_command(
    "world", "Import, show, export and query the on-board world database",
    [](CLI::App& cmd, Action& action) {
      auto o = std::make_shared<Options>();
      cmd.require_subcommand(1);
      CLI::App* imp = cmd.add_subcommand(
          "import", "Import .plan, WPL, GeoJSON, ASTM F3548 or SRTM files in one transaction");
      imp->add_option("--db", o->db, "world database (created if missing)")->required();
      imp->add_option("files", o->files, "source files (kind detected by content)")->required();
      imp->add_option("--as", o->as,
                      "treat every file as this kind: plan, wpl, geojson, f3548, srtm");
      imp->callback([&action, o] { action = [o] { return run_import(*o); }; });

      CLI::App* show = cmd.add_subcommand("show", "Summarise the stored world");
      show->add_option("--db", o->db, "world database")->required();
      show->add_flag("--json", o->json, "machine-readable (docs/formats/world-show.md)");
      show->callback([&action, o] { action = [o] { return run_show(*o); }; });

      CLI::App* exp =
          cmd.add_subcommand("export", "Write the world as GeoJSON, a plan as .plan/WPL");
      exp->add_option("--db", o->db, "world database")->required();
      exp->add_option("--geojson", o->geojson_out,
                      "the whole world as a GeoJSON FeatureCollection");
      exp->add_option("--plan", o->plan_out, "the flight plan as a QGroundControl .plan");
      exp->add_option("--wpl", o->wpl_out, "the flight plan as QGC WPL 110 text");
      exp->add_option("--plan-name", o->plan_name, "which flight plan (default: the first)");
      exp->callback([&action, o] { action = [o] { return run_export(*o); }; });

      CLI::App* query =
          cmd.add_subcommand("query", "Volumes at a point, or landing sites near one");
      query->add_option("--db", o->db, "world database")->required();
      query->add_option("--at", o->at, "LAT,LON,ALT_AMSL_M[,T] (T: UTC seconds or RFC 3339)");
      query->add_option("--near", o->near, "LAT,LON");
      query->add_option("--radius", o->radius_m, "metres (with --near)")->default_val(1000.0);
      query->add_flag("--json", o->json, "machine-readable output");
      query->callback([&action, o] { action = [o] { return run_query(*o); }; });
    });

}  // namespace
}  // namespace haven::app
