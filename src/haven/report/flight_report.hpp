#pragma once
// What a flight report draws (docs/formats/report.md), as plain values: the world as at the
// start, the compiled model and the mode, the truth track once a second, the timeline, the
// planned mission and every decision the Decision Maker offered with its full search trace.
// The caller (`haven simulate`) fills it from a closed-loop run; this module knows nothing of
// the loop, the runtime or the simulator.
//
// Contract: `render_flight_report` is a pure function of its input: the same report gives the
// same bytes (fixed number formatting, the input's order, no clock). The page is one
// self-contained HTML document — inline CSS and SVG, no script, no external resource. Every
// text of the input is escaped.
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "haven/fml/compiled_model.hpp"
#include "haven/planning/plan.hpp"
#include "haven/world/world.hpp"

namespace haven::report {

// The truth at one instant: world ENU metres, altitude AMSL and AGL, charge.
struct TrackSample {
  double t_s = 0;
  double east_m = 0;
  double north_m = 0;
  double alt_amsl_m = 0;
  double alt_agl_m = 0;
  double soc_fraction = 0;
};

struct Event {
  double t_s = 0;
  std::string kind;  // fault_injected, procedure_started, decision, plan_adopted, …
  std::string text;
};

// A decision the Decision Maker offered (it changed the plan), with its search trace.
struct OfferedDecision {
  double t_s = 0;
  planning::Decision decision;
};

struct MissionWaypoint {
  std::string label;  // name, or the 1-based index when unnamed
  double east_m = 0;
  double north_m = 0;
};

struct FlightReport {
  std::string title;                                         // e.g. the scenario name
  std::vector<std::pair<std::string, std::string>> summary;  // key → value, in this order
  std::shared_ptr<const world::World> world;                 // may be null: no map geometry
  std::shared_ptr<const fml::CompiledModel> model;           // may be null: no D-matrix
  std::string mode;                                          // the mode whose D-matrix is shown
  std::string mission_name;
  std::vector<MissionWaypoint> mission;  // the planned track, in order
  std::vector<TrackSample> track;        // ascending t_s
  std::vector<Event> events;             // ascending t_s
  std::vector<OfferedDecision> decisions;
};

// Caps that keep a page readable; what is left out is counted on the page.
struct ReportOptions {
  std::size_t tree_nodes_drawn = 80;     // per decision, in the SVG tree
  std::size_t tree_nodes_listed = 400;   // per decision, in the node table
  std::size_t dmatrix_max_faults = 120;  // columns
  std::size_t dmatrix_max_tests = 200;   // rows
};

std::string render_flight_report(const FlightReport& report, const ReportOptions& options = {});

}  // namespace haven::report
