#pragma once
// The flight profiles (the paper's Figure 9): time series of the truth track — where (east,
// north), how high (AGL), how much charge — with vertical marks at the times that matter: the
// fault injected (red), the active diagnosis (magenta) and the contingency decision and plan
// adopted (green).
#include <string>
#include <string_view>
#include <vector>

#include "haven/report/flight_report.hpp"
#include "haven/report/svg.hpp"

namespace haven::report {

struct Series {
  std::string name;
  std::string color;
  std::vector<Point2> points;  // (t_s, value)
};

struct Mark {
  double t_s = 0;
  std::string label;  // short, drawn on top of the line
  std::string color;
  std::string text;  // the event's text, for the table of marks
};

// The marked events, in the events' order: fault_injected, procedure_started,
// procedure_ended, decision, plan_adopted, landed, parachute.
std::vector<Mark> marks_from_events(const std::vector<Event>& events);

// One chart over [t_begin_s, t_end_s]; the y range fits the series (padded). Labels of marks
// closer than a few pixels go on successive rows.
std::string draw_profile(const std::vector<Series>& series, const std::vector<Mark>& marks,
                         std::string_view y_label, double t_begin_s, double t_end_s,
                         double width_px = 1000, double height_px = 260);

// The three charts of a report (horizontal position, height AGL, state of charge) with their
// captions, as figure markup for the page.
struct ProfileFigure {
  std::string svg;
  std::string caption;
};
std::vector<ProfileFigure> draw_profiles(const FlightReport& report);

}  // namespace haven::report
