#pragma once
// The search tree of one decision (the paper's Figure 7), drawn as a layered tree: one row per
// depth, the children of a node in the order the search explored them, a box per node named by
// its schema and main argument, coloured by its verdict (chosen green, accepted black, rejected
// red, not applicable red dashed, pruned blue), the full arguments and the rejection reason as
// the box's tooltip and on its third line.
#include <cstddef>
#include <string>

#include "haven/planning/plan.hpp"

namespace haven::report {

struct TreeDrawing {
  std::string svg;           // inline SVG
  std::size_t drawn = 0;     // nodes drawn
  std::size_t left_out = 0;  // nodes of the trace not drawn (over the cap, or orphans)
};

// Draws at most `max_nodes` nodes: the first ones in exploration order whose parent is drawn,
// so the drawing is a connected top of the tree.
TreeDrawing draw_tree(const planning::Trace& trace, std::size_t max_nodes);

// The node's colour and its one-line label ("DA site=EAST route=r2").
std::string verdict_color(planning::Verdict verdict);
std::string node_label(const planning::TraceNode& node);

}  // namespace haven::report
