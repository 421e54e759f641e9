#include "haven/report/map.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "haven/report/svg.hpp"

namespace haven::report {

namespace {

constexpr const char* kOwnColor = "#2f6fd0";
constexpr const char* kOtherColors[] = {"#e6b800", "#e67e22"};
constexpr const char* kNoFlyColor = "#c0392b";
constexpr const char* kFenceColor = "#7d3c98";
constexpr const char* kPlannedColor = "#1e9e3e";
constexpr const char* kFlownColor = "#111111";
constexpr const char* kRejectedColor = "#d00000";
constexpr const char* kAcceptedColor = "#808080";
constexpr const char* kChosenColor = "#00a000";

std::vector<Point2> ring_of(const world::Footprint& footprint) {
  std::vector<Point2> ring;
  for (const auto& p : footprint.enu_polygon.outer()) ring.push_back({p.x(), p.y()});
  return ring;
}

// The corners of the outline's bounding box: a label at the north-west corner sits just above
// the outline (at the south-west one, just below), where it covers nothing inside.
Point2 top_left(const std::vector<Point2>& ring) {
  if (ring.empty()) return {};
  Point2 c = ring.front();
  for (const auto& p : ring) c = {std::min(c.x, p.x), std::max(c.y, p.y)};
  return c;
}

Point2 bottom_left(const std::vector<Point2>& ring) {
  if (ring.empty()) return {};
  Point2 c = ring.front();
  for (const auto& p : ring) c = {std::min(c.x, p.x), std::min(c.y, p.y)};
  return c;
}

std::string band_text(const world::AltitudeBand& band) {
  return fmt::format("{:.1f} to {:.1f} m AMSL", band.lower_amsl_m, band.upper_amsl_m);
}

std::string display_name(const std::string& id, const std::string& name) {
  return name.empty() || name == id ? id : fmt::format("{} ({})", name, id);
}

void draw_world(SvgFigure& fig, const world::World& world) {
  std::size_t others = 0;
  for (const auto& v : world.volumes()) {
    Style s;
    s.stroke_width = 1.2;
    s.opacity = v.kind == world::VolumeKind::own_operating ? 0.55 : 0.6;
    switch (v.kind) {
      case world::VolumeKind::own_operating:
        s.stroke = kOwnColor;
        s.fill = "#cfe0fa";
        break;
      case world::VolumeKind::reserved_other:
        s.stroke = kOtherColors[others % 2];
        s.fill = others % 2 == 0 ? "#fbeaa0" : "#f8c89a";
        ++others;
        break;
      case world::VolumeKind::no_fly:
        s.stroke = kNoFlyColor;
        s.fill = "#f3c0ba";
        s.dash = "4 3";
        break;
    }
    s.title = fmt::format("volume {}: {}{}, {}", display_name(v.id, v.name), to_string(v.kind),
                          v.owner.empty() ? "" : ", owner " + v.owner, band_text(v.band));
    const auto ring = ring_of(v.footprint);
    fig.polygon(ring, s);
    fig.label(top_left(ring), v.name.empty() ? v.id : v.name, 10, s.stroke, {2, -3});
  }
  for (const auto& o : world.obstacles()) {
    Style s;
    s.stroke = "#555";
    s.fill = "#999";
    s.opacity = 0.7;
    s.title =
        fmt::format("obstacle {}: top {:.1f} m AMSL", display_name(o.id, o.name), o.top_amsl_m);
    fig.polygon(ring_of(o.footprint), s);
  }
  for (const auto& f : world.fences()) {
    Style s;
    s.stroke = kFenceColor;
    s.stroke_width = 2.5;
    s.dash = f.inclusion ? "2 3" : "8 4";
    s.fill = f.inclusion ? "none" : "#7d3c98";
    s.opacity = f.inclusion ? 1.0 : 0.85;
    std::string what = f.inclusion ? "keep in" : "keep out";
    if (!f.requires_function.empty())
      what += fmt::format(" (may be crossed with {})", f.requires_function);
    s.title = fmt::format("fence {}: {}, {}", display_name(f.id, f.name), what, band_text(f.band));
    const auto ring = ring_of(f.footprint);
    // The fill only tints the keep-out area; the outline carries the tooltip.
    if (!f.inclusion) {
      Style tint = s;
      tint.stroke = "none";
      tint.opacity = 0.12;
      tint.title.clear();
      fig.polygon(ring, tint);
    }
    s.fill = "none";
    fig.polygon(ring, s);
    fig.label(bottom_left(ring), "fence " + (f.name.empty() ? f.id : f.name), 10, kFenceColor,
              {2, 12});
  }
}

void draw_sites(SvgFigure& fig, const world::World& world) {
  for (const auto& site : world.sites()) {
    Style s;
    s.stroke = site.open ? "#000" : "#999";
    s.fill = "#fff";
    s.stroke_width = 2;
    s.title = fmt::format("landing site {}: {}, {}, ground {:.1f} m AMSL",
                          display_name(site.id, site.name), site.kind,
                          site.open ? "open" : "closed", site.ground_amsl_m);
    const Point2 at{site.enu.x(), site.enu.y()};
    fig.circle(at, 8, s);
    fig.label(at, "H " + site.id + (site.open ? "" : " (closed)"), 12, site.open ? "#000" : "#999",
              {11, 4});
  }
}

std::vector<Point2> xy(const std::vector<planning::Position>& points) {
  std::vector<Point2> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back({p.east_m, p.north_m});
  return out;
}

std::string route_title(const ConsideredRoute& r) {
  std::string text = fmt::format("decision {} at t = {:.1f} s, node {}: {}", r.decision + 1,
                                 r.decision_t_s, r.node, r.schema);
  if (!r.site.empty()) text += " to " + r.site;
  if (!r.route.empty()) text += " via " + r.route;
  text += fmt::format(" — {}", planning::to_string(r.verdict));
  if (!r.reason.empty()) text += ": " + r.reason;
  return text;
}

}  // namespace

std::string rejection_text(const planning::TraceNode& node) {
  if (!node.rejection) return {};
  if (node.rejection->detail.empty()) return node.rejection->check;
  return node.rejection->check + ": " + node.rejection->detail;
}

std::vector<ConsideredRoute> considered_routes(const std::vector<OfferedDecision>& decisions) {
  std::vector<ConsideredRoute> out;
  for (std::size_t d = 0; d < decisions.size(); ++d) {
    for (const auto& n : decisions[d].decision.trace.nodes) {
      if (n.route.size() < 2) continue;
      ConsideredRoute r;
      r.decision = d;
      r.decision_t_s = decisions[d].t_s;
      r.node = n.id;
      r.schema = n.schema;
      if (auto it = n.args.find("site"); it != n.args.end()) r.site = it->second;
      if (auto it = n.args.find("route"); it != n.args.end()) r.route = it->second;
      r.verdict = n.verdict;
      r.reason = rejection_text(n);
      r.points = &n.route;
      out.push_back(std::move(r));
    }
  }
  return out;
}

std::string draw_map(const FlightReport& report, double width_px, double height_px) {
  SvgFigure fig(width_px, height_px, true);
  if (report.world) draw_world(fig, *report.world);

  if (report.mission.size() >= 2) {
    Style s;
    s.stroke = kPlannedColor;
    s.dash = "7 5";
    s.stroke_width = 1.6;
    s.title = "planned track" + (report.mission_name.empty() ? "" : ": " + report.mission_name);
    std::vector<Point2> pts;
    for (const auto& w : report.mission) pts.push_back({w.east_m, w.north_m});
    fig.polyline(pts, s);
  }

  // Rejected first, the chosen route last, so that it is drawn on top.
  const auto routes = considered_routes(report.decisions);
  for (int pass = 0; pass < 3; ++pass) {
    for (const auto& r : routes) {
      const bool chosen = r.verdict == planning::Verdict::chosen;
      const bool rejected = r.verdict == planning::Verdict::rejected ||
                            r.verdict == planning::Verdict::not_applicable;
      if ((pass == 0) != rejected || (pass == 2) != chosen) continue;
      Style s;
      s.stroke = chosen ? kChosenColor : rejected ? kRejectedColor : kAcceptedColor;
      s.stroke_width = chosen ? 3.2 : 1.8;
      s.opacity = chosen ? 1.0 : 0.85;
      s.title = route_title(r);
      fig.polyline(xy(*r.points), s);
    }
  }
  // Where each rejection happened on its route.
  for (const auto& r : routes) {
    if (r.reason.empty()) continue;
    for (const auto& n : report.decisions[r.decision].decision.trace.nodes) {
      if (n.id != r.node || !n.rejection) continue;
      Style s;
      s.stroke = kRejectedColor;
      s.fill = kRejectedColor;
      s.title = route_title(r) + fmt::format(" (at {:.1f} E, {:.1f} N, t = {:.1f} s)",
                                             n.rejection->where.east_m, n.rejection->where.north_m,
                                             n.rejection->t_s);
      fig.circle({n.rejection->where.east_m, n.rejection->where.north_m}, 3.5, s);
    }
  }

  if (report.track.size() >= 2) {
    Style s;
    s.stroke = kFlownColor;
    s.stroke_width = 1.8;
    s.title = fmt::format("flown track, t = {:.1f} s to {:.1f} s", report.track.front().t_s,
                          report.track.back().t_s);
    std::vector<Point2> pts;
    for (const auto& t : report.track) pts.push_back({t.east_m, t.north_m});
    fig.polyline(pts, s);
  }

  for (std::size_t i = 0; i < report.mission.size(); ++i) {
    const auto& w = report.mission[i];
    Style s;
    s.stroke = kPlannedColor;
    s.fill = "#fff";
    s.title = fmt::format("waypoint {} ({:.1f} E, {:.1f} N)", w.label, w.east_m, w.north_m);
    fig.circle({w.east_m, w.north_m}, 3, s);
    fig.label({w.east_m, w.north_m}, w.label, 9, kPlannedColor, {4, -3});
  }
  if (report.world) draw_sites(fig, *report.world);

  if (!report.track.empty()) {
    Style start;
    start.stroke = kFlownColor;
    start.fill = kFlownColor;
    start.title = fmt::format("start, t = {:.1f} s", report.track.front().t_s);
    fig.circle({report.track.front().east_m, report.track.front().north_m}, 4, start);
    Style end = start;
    end.stroke = kChosenColor;
    end.fill = kChosenColor;
    end.title = fmt::format("end, t = {:.1f} s", report.track.back().t_s);
    fig.circle({report.track.back().east_m, report.track.back().north_m}, 5, end);
  }
  fig.scale_bar_m();
  return fig.render();
}

std::string map_legend_html() {
  struct Key {
    std::string swatch;  // inline style of the swatch
    std::string text;
  };
  const std::vector<Key> keys = {
      {"background:#cfe0fa;border-color:#2f6fd0", "own operating volume"},
      {"background:#fbeaa0;border-color:#e6b800", "volume reserved for another aircraft"},
      {"background:#f3c0ba;border-color:#c0392b", "no-fly volume"},
      {"background:none;border:2px dashed #7d3c98", "geofence"},
      {"background:none;border:0;border-top:2px dashed #1e9e3e", "planned track (mission)"},
      {"background:#111;height:2px", "flown track"},
      {"background:#d00000;height:2px", "route considered and rejected (hover: reason)"},
      {"background:#808080;height:2px", "route accepted, not chosen"},
      {"background:#00a000;height:3px", "route chosen"},
      {"background:#fff;border-radius:50%;width:10px;border:2px solid #000", "landing site (H)"},
  };
  std::string out = "<ul class=\"legend\">\n";
  for (const auto& k : keys)
    out += fmt::format("<li><span class=\"sw\" style=\"{}\"></span>{}</li>\n", escape(k.swatch),
                       escape(k.text));
  out += "</ul>\n";
  return out;
}

}  // namespace haven::report
