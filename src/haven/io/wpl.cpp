// "QGC WPL 110" text missions (formats.md §2): line 1 the header, then 12 TAB-separated fields
// per item (INDEX CURRENT FRAME COMMAND P1..P7 AUTOCONTINUE); row 0 is home (AMSL).
#include <charconv>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "haven/io/detail/common.hpp"
#include "haven/io/world_formats.hpp"

namespace haven::io {

namespace {

std::optional<double> to_double(std::string_view s) {
  // Trim spaces and a trailing CR, which editors leave behind.
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) s.remove_suffix(1);
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

}  // namespace

core::Result<world::WorldData> read_wpl(std::string_view text, const std::string& file) {
  core::Diagnostics diags;
  world::WorldData out;
  world::FlightPlan plan;
  plan.name = detail::file_stem(file);
  plan.source = {file, 1, 1};
  std::uint32_t line_no = 0;
  bool header = false;
  bool seen_home = false;
  double speed = 0.0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!header) {
      if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
      if (line == "QGC WPL 110") {
        header = true;
        continue;
      }
      diags.error({file, line_no, 1}, line.substr(0, 8) == "QGC WPL "
                                          ? "only \"QGC WPL 110\" is supported (ArduPilot "
                                            "style, row 0 is home)"
                                          : "expected the header \"QGC WPL 110\"");
      break;
    }
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    std::vector<std::string_view> fields;
    std::vector<std::uint32_t> columns;
    std::size_t f = 0;
    while (true) {
      const std::size_t tab = line.find('\t', f);
      fields.push_back(
          line.substr(f, tab == std::string_view::npos ? std::string_view::npos : tab - f));
      columns.push_back(static_cast<std::uint32_t>(f + 1));
      if (tab == std::string_view::npos) break;
      f = tab + 1;
    }
    if (fields.size() != 12) {
      diags.error({file, line_no, 1},
                  fmt::format("expected 12 TAB-separated fields, got {}", fields.size()),
                  "INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE");
      continue;
    }
    std::array<double, 12> v{};
    bool ok = true;
    for (std::size_t i = 0; i < 12; ++i) {
      auto d = to_double(fields[i]);
      if (!d) {
        diags.error({file, line_no, columns[i]},
                    fmt::format("field {} \"{}\" is not a number", i + 1, fields[i]));
        ok = false;
        break;
      }
      v[i] = *d;
    }
    if (!ok) continue;
    // Frame (MAV_FRAME, 8 bit) and command (MAV_CMD, 16 bit) must fit before they become ints.
    if (!(v[2] >= 0 && v[2] <= 255) || !(v[3] >= 0 && v[3] <= 65535)) {
      diags.error(
          {file, line_no, columns[2]},
          fmt::format("frame {} / command {} is not a MAV_FRAME (0…255) / MAV_CMD (0…65535)", v[2],
                      v[3]));
      continue;
    }
    const int frame = static_cast<int>(v[2]);
    const int command = static_cast<int>(v[3]);
    if (!seen_home) {
      // Row 0: home, AMSL.
      seen_home = true;
      plan.home = core::LatLon{v[8], v[9]};
      plan.home_amsl_m = v[10];
      continue;
    }
    if (command == 178) {
      if (v[5] > 0)
        speed = v[5];
      else if (v[5] == -2)
        speed = 0.0;
      continue;
    }
    if (!(command == 16 || command == 17 || command == 18 || command == 19 || command == 21 ||
          command == 22 || command == 31)) {
      continue;  // DO_* and RTL carry no waypoint
    }
    world::PlanWaypoint w;
    w.source = {file, line_no, 1};
    w.command = command == 19   ? world::WaypointCommand::loiter_time
                : command == 21 ? world::WaypointCommand::land
                : command == 22 ? world::WaypointCommand::takeoff
                                : world::WaypointCommand::waypoint;
    if (command == 16 || command == 19) w.hold_s = v[4];
    w.position = {v[8], v[9]};
    switch (frame) {
      case 0:
      case 5: w.altitude = {v[10], core::AltitudeReference::amsl}; break;
      case 3:
      case 6: w.altitude = {v[10], core::AltitudeReference::above_home}; break;
      case 10:
      case 11: w.altitude = {v[10], core::AltitudeReference::agl}; break;
      default:
        diags.error({file, line_no, columns[2]},
                    fmt::format("frame {} has no altitude reference haven can use", frame),
                    "use 0 (AMSL), 3 (relative to home) or 10 (terrain)");
        continue;
    }
    w.speed_mps = speed;
    plan.waypoints.push_back(std::move(w));
  }
  if (!header && !diags.has_errors())
    diags.error({file, 1, 1}, "empty file; expected \"QGC WPL 110\"");
  if (diags.has_errors()) return detail::parse_failure(file, std::move(diags));
  out.plans.push_back(std::move(plan));
  return out;
}

core::Result<std::string> write_wpl(const world::World& w, const world::FlightPlan& plan) {
  std::string out = "QGC WPL 110\r\n";
  const core::LatLon home = plan.home.value_or(w.frame().origin());
  const double home_amsl =
      plan.home_amsl_m.value_or(w.data().datum.home_amsl_m.value_or(w.terrain_amsl_m(home)));
  auto row = [&](int seq, int current, int frame, int command, std::array<double, 4> p, double lat,
                 double lon, double alt) {
    out += fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.8f}\t{:.8f}\t{:.6f}\t1\r\n", seq,
                       current, frame, command, p[0], p[1], p[2], p[3], lat, lon, alt);
  };
  int seq = 0;
  row(seq++, 1, 0, 16, {0, 0, 0, 0}, home.lat_deg, home.lon_deg, home_amsl);
  double speed = 0.0;
  for (const auto& p : plan.waypoints) {
    if (p.speed_mps != speed) {
      row(seq++, 0, 2, 178, {1, p.speed_mps > 0 ? p.speed_mps : -2.0, -1, 0}, 0, 0, 0);
      speed = p.speed_mps;
    }
    int frame = 3;
    double alt = p.altitude.value_m;
    switch (p.altitude.reference) {
      case core::AltitudeReference::above_home: frame = 3; break;
      case core::AltitudeReference::amsl: frame = 0; break;
      case core::AltitudeReference::agl: frame = 10; break;
      case core::AltitudeReference::ellipsoid: {
        auto amsl = core::to_amsl(p.altitude, w.data().datum);
        if (!amsl) return std::unexpected(amsl.error());
        frame = 0;
        alt = amsl->m;
        break;
      }
    }
    const double p1 = (p.command == world::WaypointCommand::waypoint ||
                       p.command == world::WaypointCommand::loiter_time)
                          ? p.hold_s
                          : 0.0;
    row(seq++, 0, frame, static_cast<int>(p.command), {p1, 0, 0, 0}, p.position.lat_deg,
        p.position.lon_deg, alt);
  }
  return out;
}

}  // namespace haven::io
