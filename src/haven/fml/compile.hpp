#pragma once
// The FML validator and compiler: ModelDecl → (CompiledModel, PropagationGraph).
//
// Validation resolves every reference (reporting the closest known name when one is unknown),
// rejects duplicates, malformed function trees, restrictions outside declared ranges,
// procedures that enable non-active tests and undeclared modes; it warns about tests no fault
// reaches, undetectable faults and the D-matrix soundness problems of diagnosis.md (see
// docs/formats/fml.md, "Checks"). Every problem is reported in one run.
//
// Compilation: for each mode, the D-matrix by bitset propagation over the cause → effect graph
// (union at OR nodes, intersection at AND nodes, Kleene iteration to the least fixed point on
// each strongly connected component so cycles are fine), the alarm windows from the delays, and
// the fault → lost / degraded function table.
#include <cstddef>
#include <string>
#include <vector>

#include "haven/core/bitset.hpp"
#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/fml/model.hpp"

namespace haven::fml {

enum class GraphNodeKind { fault, anomaly, test, effect, in_port, out_port };

struct GraphNode {
  std::string id;  // dotted path; a port is "<component path>.<port>"
  GraphNodeKind kind = GraphNodeKind::anomaly;
  Gate gate = Gate::any;
  std::size_t component = kNone;  // index into CompiledModel::components
  std::size_t item = kNone;       // fault index, test index or effect index, by kind
  core::SourceLocation where;
};

// cause → effect, present in the modes whose flag is set (empty `modes` = every mode).
struct GraphEdge {
  std::size_t from = kNone;
  std::size_t to = kNone;
  double min_s = 0;
  double max_s = 0;  // may be +infinity
  std::vector<bool> modes;
  bool wire = false;  // a connection between ports (for the system view)
};

struct EffectNode {
  std::size_t node = kNone;
  std::size_t function = kNone;
  EffectKind impact = EffectKind::lost;
};

struct PropagationGraph {
  std::size_t mode_count = 1;
  std::vector<GraphNode> nodes;
  std::vector<GraphEdge> edges;
  std::vector<std::size_t> fault_nodes;       // per fault index
  std::vector<std::size_t> test_nodes;        // per test index
  std::vector<std::vector<bool>> test_modes;  // per test: observable in mode m
  std::vector<EffectNode> effects;

  bool edge_in_mode(const GraphEdge& e, std::size_t mode) const {
    return e.modes.empty() || e.modes[mode];
  }
};

// For each node, the set of faults (bits over fault_nodes) that alone make it active in `mode`.
// With keep_all = false only the sets of tests and effects are kept (the others are released as
// soon as their consumers are done, which bounds memory on large models); the rest are empty.
std::vector<core::Bitset> propagate(const PropagationGraph& graph, std::size_t mode,
                                    bool keep_all = true);

// The earliest and latest first-firing times of every test reached by every fault in `mode`,
// by a Dijkstra-style pass per fault (Knuth's generalisation: min at OR, max at AND), sorted by
// (test, fault). latest_s is +infinity when an unbounded delay lies on the way.
std::vector<AlarmWindow> alarm_windows(const PropagationGraph& graph, std::size_t mode);

struct Compilation {
  CompiledModel model;
  PropagationGraph graph;
};

// Validates and compiles. Appends every error and warning to `diagnostics`; fails with
// ErrorKind::invalid (details: all diagnostics) when there is at least one error.
core::Result<Compilation> compile(const ModelDecl& decl, core::Diagnostics& diagnostics);

}  // namespace haven::fml
