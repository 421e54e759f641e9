#pragma once
// The map of a flight (the paper's Figure 8B) in the world's local ENU frame, north up:
// operating volumes (own blue, others' yellow/orange, no-fly red), geofences, obstacles,
// landing sites, the mission waypoints and planned track (green dashed), the flown track
// (black) and every route the Decision Maker considered — red with its rejection reason as a
// tooltip, green for the chosen one, grey for accepted alternatives.
#include <cstddef>
#include <string>
#include <vector>

#include "haven/planning/plan.hpp"
#include "haven/report/flight_report.hpp"

namespace haven::report {

// One route of one offered decision's trace (a node with a polyline of two or more points).
struct ConsideredRoute {
  std::size_t decision = 0;  // index into FlightReport::decisions
  double decision_t_s = 0;
  std::size_t node = 0;  // trace node id
  std::string schema;
  std::string site;   // args "site", may be empty
  std::string route;  // args "route", may be empty
  planning::Verdict verdict = planning::Verdict::rejected;
  std::string reason;  // "check: detail" when rejected / not applicable, else empty
  const std::vector<planning::Position>* points = nullptr;
};

// In decision order, then trace order.
std::vector<ConsideredRoute> considered_routes(const std::vector<OfferedDecision>& decisions);

// "check: detail" of a rejected node; empty without a rejection.
std::string rejection_text(const planning::TraceNode& node);

// The SVG (inline) of the map; an empty world draws only the tracks and routes.
std::string draw_map(const FlightReport& report, double width_px = 1000, double height_px = 760);

// The colour key of the map as an HTML list (escaped, inline styles only).
std::string map_legend_html();

}  // namespace haven::report
