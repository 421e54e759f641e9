#pragma once
// The DM's outputs as text (docs/formats/plan-json.md, trace-json.md): plan JSON, trace JSON,
// trace DOT (the paper's Figure 7) and GeoJSON of every route considered with its verdict
// (Figure 8B), plus the plan JSON reader `haven validate` uses. Deterministic: the same decision
// gives the same bytes. Positions are written in the world's frame (lat/lon) when a world is
// given, always also in local metres.
#include <string>
#include <string_view>

#include "haven/core/error.hpp"
#include "haven/planning/plan.hpp"
#include "haven/world/world.hpp"

namespace haven::planning {

std::string plan_to_json(const Decision& decision, const world::World* world);
std::string trace_to_json(const Decision& decision, const world::World* world);
std::string trace_to_dot(const Decision& decision);
std::string routes_to_geojson(const Decision& decision, const world::World& world);
// One line per step, for people.
std::string plan_to_text(const Decision& decision);

// Reads a plan JSON back (positions from lat/lon through `world` when given and present, else
// from east_m/north_m). Every problem is located.
core::Result<Plan> parse_plan_json(std::string_view text, std::string_view file,
                                   const world::World* world);

// A plan as a flight plan of the world (for the QGC `.plan` writer of io): goto → waypoint
// (MAV_CMD 16), maneuver → loiter for its duration at its top (19), land → land (21).
world::FlightPlan plan_to_flight_plan(const Plan& plan, const world::World& world);

}  // namespace haven::planning
