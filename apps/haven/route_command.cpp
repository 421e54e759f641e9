// `haven route`: shortest and alternative routes around the keep-outs of a world
// (docs/cli/route.md).
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "apps/haven/command.hpp"
#include "haven/io/time.hpp"
#include "haven/routing/router.hpp"
#include "haven/routing/world_scene.hpp"
#include "haven/world/load.hpp"

namespace haven::app {
namespace {

using routing::Point;

struct Options {
  std::vector<std::string> world;
  std::string from;
  std::string to;
  double alt_m = 30.0;
  std::string alt_ref = "agl";
  std::string time;
  double margin_m = 5.0;
  std::size_t alternatives = 2;
  std::vector<std::string> available;
  std::string inclusion = "fences";
  bool json = false;
  std::string geojson;
  std::string output = "-";
};

std::optional<double> number(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<core::LatLon> parse_latlon(const std::string& text) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) return std::nullopt;
  auto lat = number(std::string_view(text).substr(0, comma));
  auto lon = number(std::string_view(text).substr(comma + 1));
  if (!lat || !lon) return std::nullopt;
  core::LatLon p{*lat, *lon};
  if (!core::is_valid(p)) return std::nullopt;
  return p;
}

// Coordinates rounded to 1e-8 degrees (about a millimetre) so the output is stable and short.
double round8(double deg) { return std::round(deg * 1e8) / 1e8; }
double round3(double m) { return std::round(m * 1e3) / 1e3; }

int run(const Options& opts) {
  auto usage = [](std::string message) {
    return report(core::Error{core::ErrorKind::usage, std::move(message), {}});
  };
  const auto from = parse_latlon(opts.from);
  if (!from) return usage(fmt::format("--from: expected LAT,LON in degrees, got '{}'", opts.from));
  const auto to = parse_latlon(opts.to);
  if (!to) return usage(fmt::format("--to: expected LAT,LON in degrees, got '{}'", opts.to));
  if (!std::isfinite(opts.alt_m)) return usage("--alt-m must be finite");
  if (!std::isfinite(opts.margin_m) || opts.margin_m < 0) return usage("--margin-m must be >= 0");
  if (opts.alt_ref != "agl" && opts.alt_ref != "amsl")
    return usage(fmt::format("--alt-ref must be agl or amsl, got '{}'", opts.alt_ref));
  double t_s = -world::kInf, until_s = world::kInf;
  if (!opts.time.empty()) {
    if (auto v = number(opts.time))
      t_s = *v;
    else if (auto r = io::parse_rfc3339(opts.time))
      t_s = *r;
    else
      return usage(fmt::format("--time: expected UTC seconds or RFC 3339, got '{}'", opts.time));
    until_s = t_s;
  }
  routing::WorldSceneOptions scene_options;
  scene_options.available_functions.insert(opts.available.begin(), opts.available.end());
  scene_options.until_s = until_s;
  if (opts.inclusion == "none")
    scene_options.inclusion = routing::InclusionSource::none;
  else if (opts.inclusion == "fences")
    scene_options.inclusion = routing::InclusionSource::fences;
  else if (opts.inclusion == "own")
    scene_options.inclusion = routing::InclusionSource::own_volumes;
  else if (opts.inclusion == "both")
    scene_options.inclusion = routing::InclusionSource::fences_and_own_volumes;
  else
    return usage(
        fmt::format("--inclusion must be none, fences, own or both, got '{}'", opts.inclusion));

  std::vector<std::filesystem::path> sources(opts.world.begin(), opts.world.end());
  auto loaded = world::load_world(sources);
  if (!loaded) return report(loaded.error());
  const world::World& w = *loaded;
  const double alt_amsl_m =
      opts.alt_ref == "agl" ? opts.alt_m + w.terrain_amsl_m(*from) : opts.alt_m;
  const routing::Scene scene = routing::keep_outs_from_world(w, alt_amsl_m, t_s, scene_options);
  auto router = routing::Router::build(scene, routing::RouterOptions{.margin_m = opts.margin_m});
  if (!router) return report(router.error());
  const world::Point2 a = w.to_enu(*from), b = w.to_enu(*to);
  const routing::RouteResult result =
      router->route(Point(a.x(), a.y()), Point(b.x(), b.y()), opts.alternatives);

  auto latlon_of = [&](const Point& p) { return w.to_latlon(world::Point2(p.x(), p.y())); };
  std::string text;
  if (opts.json) {
    nlohmann::ordered_json j;
    j["status"] = std::string(routing::to_string(result.status));
    j["reason"] = result.reason;
    j["alt_amsl_m"] = round3(alt_amsl_m);
    j["margin_m"] = opts.margin_m;
    j["keep_outs"] = nlohmann::ordered_json::array();
    for (const auto& k : scene.keep_outs) j["keep_outs"].push_back(k.id);
    j["routes"] = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < result.routes.size(); ++i) {
      const routing::Route& r = result.routes[i];
      nlohmann::ordered_json jr;
      jr["rank"] = i;
      jr["length_m"] = round3(r.length_m);
      jr["exit_leg"] = r.exit_leg;
      jr["exited"] = r.exited;
      std::vector<std::string> wrapped;
      for (std::size_t k : r.wrapped) wrapped.push_back(scene.keep_outs[k].id);
      jr["wraps"] = wrapped;
      jr["points"] = nlohmann::ordered_json::array();
      for (const Point& p : r.points) {
        const core::LatLon ll = latlon_of(p);
        jr["points"].push_back({{"lat", round8(ll.lat_deg)},
                                {"lon", round8(ll.lon_deg)},
                                {"east_m", round3(p.x())},
                                {"north_m", round3(p.y())}});
      }
      j["routes"].push_back(std::move(jr));
    }
    text = j.dump(2) + "\n";
  } else if (result.status == routing::RouteStatus::found) {
    text += fmt::format("{} route(s) at {:.1f} m AMSL, margin {} m, {} keep-out(s) considered\n",
                        result.routes.size(), alt_amsl_m, opts.margin_m, scene.keep_outs.size());
    for (std::size_t i = 0; i < result.routes.size(); ++i) {
      const routing::Route& r = result.routes[i];
      text += fmt::format(
          "route {}: {:.1f} m, {} points{}\n", i, r.length_m, r.points.size(),
          r.exit_leg ? fmt::format(" (first leaves {})", fmt::join(r.exited, ", ")) : "");
      for (const Point& p : r.points) {
        const core::LatLon ll = latlon_of(p);
        text += fmt::format("  {:.8f},{:.8f}  (E {:.1f} m, N {:.1f} m)\n", ll.lat_deg, ll.lon_deg,
                            p.x(), p.y());
      }
    }
  }
  if (!opts.geojson.empty()) {
    nlohmann::ordered_json fc;
    fc["type"] = "FeatureCollection";
    fc["features"] = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < result.routes.size(); ++i) {
      nlohmann::ordered_json coords = nlohmann::ordered_json::array();
      for (const Point& p : result.routes[i].points) {
        const core::LatLon ll = latlon_of(p);
        coords.push_back({round8(ll.lon_deg), round8(ll.lat_deg)});
      }
      fc["features"].push_back(
          {{"type", "Feature"},
           {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
           {"properties",
            {{"kind", "route"}, {"rank", i}, {"length_m", round3(result.routes[i].length_m)}}}});
    }
    if (const int code = write_output(opts.geojson, fc.dump(2) + "\n"); code != 0) return code;
  }
  if (!text.empty())
    if (const int code = write_output(opts.output, text); code != 0) return code;
  if (result.status != routing::RouteStatus::found) {
    fmt::print(stderr, "haven: no route ({}): {}\n", routing::to_string(result.status),
               result.reason);
    return 1;
  }
  return 0;
}

const bool kRegistered = register_command(
    "route", "Shortest and alternative routes around keep-out airspace, fences and obstacles",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("--world", opts->world, "world sources (GeoJSON, F3548, .plan, .sqlite, ...)")
          ->required();
      cmd.add_option("--from", opts->from, "start LAT,LON (degrees)")->required();
      cmd.add_option("--to", opts->to, "goal LAT,LON (degrees)")->required();
      cmd.add_option("--alt-m", opts->alt_m, "flight altitude, m (default 30)");
      cmd.add_option("--alt-ref", opts->alt_ref, "agl (above the terrain at --from) or amsl");
      cmd.add_option("--time", opts->time,
                     "UTC seconds or RFC 3339; default: every volume counts whatever its time");
      cmd.add_option("--margin-m", opts->margin_m, "safety margin around keep-outs, m (default 5)");
      cmd.add_option("--alternatives", opts->alternatives,
                     "alternatives besides the shortest (default 2)");
      cmd.add_option(
          "--available", opts->available,
          "a function that is available (fences requiring it may be crossed); repeatable");
      cmd.add_option("--inclusion", opts->inclusion,
                     "stay inside: none, fences (default), own, both");
      auto* json = cmd.add_flag("--json", opts->json, "print JSON (docs/formats/route-json.md)");
      cmd.add_option("--geojson", opts->geojson,
                     "write the routes as GeoJSON LineStrings to this file")
          ->excludes(json);
      cmd.add_option("-o,--output", opts->output, "write to this file instead of stdout");
      cmd.callback([&action, opts] { action = [opts] { return run(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
