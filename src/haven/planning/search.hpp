#pragma once
// The Decision Maker's search (paper, Algorithm 1; decision.md "Search"): recursive
// backtracking over the schemas in their order, keeping only the active path. Mode `first`
// returns the first safe plan in schema order; mode `best` is depth-first branch and bound over
// the plan order of `better` (plan.hpp). Bounded by Options::budget; when it runs out the best
// plan so far is returned, else the first of LI, P that passes. Every plan emitted has passed
// Options::checker when one is given; a plan it rejects is treated as a failed branch.
#include "haven/planning/plan.hpp"
#include "haven/planning/schema.hpp"

namespace haven::planning {

struct Problem {
  const fml::CompiledModel& model;
  const Mission& mission;
  const State& state;
  const Health& health;
  const Airspace& airspace;
  const EnergyModel& energy;
  const AircraftLimits& limits;
};

// `schemas` defaults to table1_schemas().
Decision decide(const Problem& problem, const Options& options);
Decision decide(const Problem& problem, const Options& options, const SchemaSet& schemas);

// The root node the search starts from (exposed for tests and the validator's tooling).
Node root_node(const Problem& problem);

}  // namespace haven::planning
