#pragma once
// The shared halves of every schema (paper, Algorithm 1 lines 7–8):
//   predict_forward(X, F, Y): flies the outcome's actions from the node's state — time, energy
//     (nominal and pessimistic, from the EnergyModel), position, clamped to the restrictions;
//   is_safe: every check of decision.md along each whole leg — terrain floor and ceiling,
//     obstacles, others' volumes in their windows, the own volume unless emergency, fence
//     crossings and the functions they need, speed and climb limits, SoC reserves.
// The first failed check is returned as a Rejection naming the check, the place and the time.
#include <array>
#include <expected>
#include <optional>
#include <vector>

#include "haven/planning/schema.hpp"

namespace haven::planning {

struct Prediction {
  // X' (state, battery, next, severity, …). Its caps are left empty (the search computes them
  // for a node it expands), its health too when the outcome ends the plan.
  Node node;
  std::vector<Step> steps;
  std::vector<Position> polyline;  // the positions flown, start first
};

// The climb out of one node (a start below the height floor: straight up to it before the first
// leg) is the same for every candidate of that node with the same `emergency`: a memo that the
// search keeps per node expansion lets the candidates after the first reuse it instead of
// flying and checking it again. Empty at the start of each expansion; never shared by nodes.
struct ClimbOut {
  std::optional<Rejection> rejection;  // the climb is unsafe: every such candidate fails
  Position position;                   // else where, when and how it ends
  double t_s = 0;
  double ground_speed_mps = 0;
  Battery battery;
};
struct ClimbOutMemo {
  std::optional<ClimbOut> by_emergency[2];
};

// The pessimistic halves of a candidate's segments in flight order, each with what it was
// flown from: pessimistic_end records them, and predict_forward of the same candidate replays
// them (EnergyModel::fly_with) instead of running them again. A segment whose start or inputs
// differ from the next entry's is flown afresh.
struct PessimisticLeg {
  std::array<double, 6> inputs{};  // start charge, horizontal, speed, climb, rate, hover
  PessimisticSegment energy;
};
using PessimisticTape = std::vector<PessimisticLeg>;

std::expected<Prediction, Rejection> predict_forward(const Context& ctx, const Node& node,
                                                     const Outcome& outcome,
                                                     std::string_view schema,
                                                     ClimbOutMemo* climb_out = nullptr,
                                                     const PessimisticTape* tape = nullptr);

// Where predict_forward's prediction of `outcome` ends, its time and pessimistic charge, bit for
// bit whenever that prediction passes — from the legs' geometry and the pessimistic battery run
// alone, without checks, steps or the nominal run (best mode's exact figures of a candidate
// before its full prediction; the energy margin and duration of the plan order read nothing
// else). Of the climb-out memo only what the full prediction kept is read. `tape` (optional)
// receives the segments' pessimistic halves. nullopt when the outcome cannot be flown at all; a
// value says nothing about the checks.
struct FlightEnd {
  double t_s = 0;
  double soc_pessimistic = 0;
};
std::optional<FlightEnd> pessimistic_end(const Context& ctx, const Node& node,
                                         const Outcome& outcome,
                                         const ClimbOutMemo* climb_out = nullptr,
                                         PessimisticTape* tape = nullptr);

// Whether one straight leg flown by the node's aircraft is safe. `emergency` lifts the own
// volume; `lift_floor` the height floor (a climb out, a maneuver, the final descent — terrain
// clearance still holds except when `landing`); `exempt_volumes` ignores the node's exempt
// volumes (the first leg out of a start inside one).
struct LegFlags {
  bool emergency = false;
  bool lift_floor = false;
  bool exempt_volumes = false;
  bool landing = false;
};
std::optional<Rejection> is_safe(const Context& ctx, const Node& node, const Leg& leg,
                                 const LegFlags& flags);

// Height above terrain of a position.
double agl_m(const Airspace& airspace, const Position& p);

// The commanded speed after the restrictions (ground_speed_mps, speed_mps) and aircraft limit.
double effective_speed_mps(const Context& ctx, const Capabilities& caps, double requested_mps);
double effective_climb_mps(const Context& ctx, const Capabilities& caps);
double effective_descent_mps(const Context& ctx, const Capabilities& caps);

// The height band a leg must stay in: [floor, ceiling] above terrain.
double floor_agl_m(const Context& ctx, const Capabilities& caps);
double ceiling_agl_m(const Context& ctx, const Capabilities& caps);

}  // namespace haven::planning
