#include "haven/report/profile.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace haven::report {

namespace {

struct MarkStyle {
  std::string_view kind;
  std::string_view label;
  std::string_view color;
};

constexpr MarkStyle kMarked[] = {
    {"fault_injected", "fault", "#d00000"},      {"procedure_started", "AD start", "#c000c0"},
    {"procedure_ended", "AD end", "#c000c0"},    {"decision", "decision", "#00a000"},
    {"plan_adopted", "plan adopted", "#00a000"}, {"landed", "landed", "#006000"},
    {"parachute", "parachute", "#006000"},
};

std::string series_caption(const std::vector<Series>& series) {
  std::string out;
  for (const auto& s : series) out += fmt::format("{}{}", out.empty() ? "" : ", ", s.name);
  return out;
}

}  // namespace

std::vector<Mark> marks_from_events(const std::vector<Event>& events) {
  std::vector<Mark> marks;
  for (const auto& e : events)
    for (const auto& m : kMarked)
      if (e.kind == m.kind)
        marks.push_back({e.t_s, std::string(m.label), std::string(m.color), e.text});
  return marks;
}

std::string draw_profile(const std::vector<Series>& series, const std::vector<Mark>& marks,
                         std::string_view y_label, double t_begin_s, double t_end_s,
                         double width_px, double height_px) {
  SvgFigure fig(width_px, height_px, false);
  Bounds value;
  for (const auto& s : series)
    for (const auto& p : s.points) value.include({t_begin_s, p.y});
  if (value.empty) value.include({t_begin_s, 0});
  value.pad(0.08);
  Bounds b;
  b.include({t_begin_s, value.min_y});
  b.include({std::max(t_end_s, t_begin_s + 1), value.max_y});
  fig.set_bounds(b);
  fig.axes("t [s]", y_label);
  for (const auto& s : series) {
    Style style;
    style.stroke = s.color;
    style.stroke_width = 1.6;
    style.title = s.name;
    fig.polyline(s.points, style);
  }
  // Greedy rows: a label goes on the first row whose last label is far enough to the left.
  const double min_gap = (b.max_x - b.min_x) * 0.07;
  std::vector<double> row_end;
  for (const auto& m : marks) {
    std::size_t row = 0;
    while (row < row_end.size() && m.t_s < row_end[row] + min_gap) ++row;
    if (row == row_end.size()) row_end.push_back(m.t_s);
    row_end[row] = m.t_s;
    fig.vertical_marker(m.t_s, m.label, m.color, static_cast<int>(row));
  }
  return fig.render();
}

std::vector<ProfileFigure> draw_profiles(const FlightReport& report) {
  std::vector<ProfileFigure> out;
  const auto marks = marks_from_events(report.events);
  double t0 = 0, t1 = 1;
  if (!report.track.empty()) {
    t0 = report.track.front().t_s;
    t1 = report.track.back().t_s;
  }
  for (const auto& e : report.events) t1 = std::max(t1, e.t_s);

  Series east{"east [m] (blue)", "#1f5fbf", {}}, north{"north [m] (orange)", "#e67e22", {}};
  Series agl{"height AGL [m]", "#111111", {}}, soc{"state of charge [%]", "#1e7e34", {}};
  for (const auto& s : report.track) {
    east.points.push_back({s.t_s, s.east_m});
    north.points.push_back({s.t_s, s.north_m});
    agl.points.push_back({s.t_s, s.alt_agl_m});
    soc.points.push_back({s.t_s, s.soc_fraction * 100});
  }
  const std::string marks_note =
      " Marks: fault injected (red), active diagnosis (magenta), contingency decision, plan "
      "adopted and landing (green).";
  std::vector<Series> horizontal = {east, north};
  out.push_back({draw_profile(horizontal, marks, "position [m]", t0, t1),
                 "Horizontal profile: " + series_caption(horizontal) +
                     " of the flown track in the world frame." + marks_note});
  out.push_back({draw_profile({agl}, marks, "height AGL [m]", t0, t1),
                 "Vertical profile: height above ground of the flown track." + marks_note});
  out.push_back({draw_profile({soc}, marks, "state of charge [%]", t0, t1),
                 "State of charge of the battery." + marks_note});
  return out;
}

}  // namespace haven::report
