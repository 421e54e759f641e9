#include "haven/fml/export.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

namespace haven::fml {

std::string dmatrix_csv(const CompiledModel& model, std::size_t mode) {
  const ModeMatrix& m = model.matrices.at(mode);
  std::string out = "test,active";
  for (const auto& f : model.faults) out += "," + f.id;
  out += "\n";
  for (std::size_t t = 0; t < model.tests.size(); ++t) {
    if (!m.observable[t]) continue;
    out += model.tests[t].id;
    out += model.tests[t].active ? ",1" : ",0";
    for (std::size_t f = 0; f < model.faults.size(); ++f) out += m.cover[t].test(f) ? ",1" : ",0";
    out += "\n";
  }
  return out;
}

std::string dmatrix_text(const CompiledModel& model, std::size_t mode) {
  const ModeMatrix& m = model.matrices.at(mode);
  std::string out =
      fmt::format("D-matrix of mode '{}': {} observable tests x {} faults\n", m.mode,
                  std::count(m.observable.begin(), m.observable.end(), true), model.faults.size());
  out += "fault columns:\n";
  for (std::size_t f = 0; f < model.faults.size(); ++f)
    out += fmt::format("  {:>4}  {}\n", f + 1, model.faults[f].id);
  std::size_t width = 4;
  for (std::size_t t = 0; t < model.tests.size(); ++t)
    if (m.observable[t]) width = std::max(width, model.tests[t].id.size());
  // Column ruler: the last digit of each column number, a '|' every tenth column.
  std::string ruler;
  for (std::size_t f = 0; f < model.faults.size(); ++f)
    ruler += (f + 1) % 10 == 0 ? '|' : static_cast<char>('0' + (f + 1) % 10);
  out += fmt::format("{:<{}}  AD  {}\n", "test", width, ruler);
  for (std::size_t t = 0; t < model.tests.size(); ++t) {
    if (!m.observable[t]) continue;
    std::string row;
    for (std::size_t f = 0; f < model.faults.size(); ++f) row += m.cover[t].test(f) ? '1' : '.';
    out += fmt::format("{:<{}}  {}  {}\n", model.tests[t].id, width,
                       model.tests[t].active ? "AD" : "  ", row);
  }
  return out;
}

namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string delay_label(const GraphEdge& e) {
  if (e.min_s == 0 && e.max_s == 0) return "";
  if (std::isinf(e.max_s)) return fmt::format("[{}, inf] s", e.min_s);
  return fmt::format("[{}, {}] s", e.min_s, e.max_s);
}

}  // namespace

std::string dot_system(const Compilation& c) {
  const CompiledModel& model = c.model;
  const PropagationGraph& g = c.graph;
  std::string out = fmt::format("digraph {} {{\n", quoted(model.system + " system"));
  out += "  rankdir=LR;\n  compound=true;\n  node [fontname=\"Helvetica\", fontsize=10];\n";
  out += "  edge [fontname=\"Helvetica\", fontsize=8];\n";
  // Nodes grouped by component; components nested as clusters.
  std::vector<std::vector<std::size_t>> nodes_of(model.components.size());
  std::vector<std::size_t> top_nodes;
  for (std::size_t v = 0; v < g.nodes.size(); ++v) {
    if (g.nodes[v].component == kNone) {
      top_nodes.push_back(v);
    } else {
      nodes_of[g.nodes[v].component].push_back(v);
    }
  }
  std::vector<std::vector<std::size_t>> children(model.components.size());
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < model.components.size(); ++i) {
    if (model.components[i].parent == kNone) {
      roots.push_back(i);
    } else {
      children[model.components[i].parent].push_back(i);
    }
  }
  auto node_line = [&](std::size_t v, const std::string& indent) {
    const GraphNode& n = g.nodes[v];
    const std::string local = n.id.substr(n.id.rfind('.') + 1);
    std::string attrs;
    switch (n.kind) {
      case GraphNodeKind::fault: attrs = "shape=box, style=filled, fillcolor=\"#f4cccc\""; break;
      case GraphNodeKind::anomaly: attrs = "shape=ellipse"; break;
      case GraphNodeKind::test: {
        const bool active = model.tests[n.item].active;
        attrs = fmt::format("shape=octagon, style=filled, fillcolor=\"{}\"",
                            active ? "#cfe2f3" : "#d9ead3");
        break;
      }
      case GraphNodeKind::effect:
        attrs = "shape=diamond, style=filled, fillcolor=\"#fff2cc\"";
        break;
      case GraphNodeKind::in_port: attrs = "shape=cds, fontsize=8"; break;
      case GraphNodeKind::out_port:
        attrs = "shape=cds, fontsize=8, style=filled, fillcolor=\"#eeeeee\"";
        break;
    }
    std::string label = local;
    if (n.kind == GraphNodeKind::test && model.tests[n.item].active) label = "AD " + label;
    if (n.kind == GraphNodeKind::effect && g.effects[n.item].function != kNone)
      label += "\\nE: " + model.functions[g.effects[n.item].function].id;
    if (n.gate == Gate::all && n.kind != GraphNodeKind::fault) label += "\\n(AND)";
    return fmt::format("{}{} [label={}, {}];\n", indent, quoted(n.id), quoted(label), attrs);
  };
  auto cluster = [&](auto&& self, std::size_t ci, const std::string& indent) -> void {
    const auto& comp = model.components[ci];
    out += fmt::format("{}subgraph {} {{\n", indent, quoted("cluster_" + comp.id));
    out += fmt::format("{}  label={};\n{}  style=rounded;\n", indent,
                       quoted(comp.id.substr(comp.id.rfind('.') + 1)), indent);
    for (std::size_t v : nodes_of[ci]) out += node_line(v, indent + "  ");
    for (std::size_t child : children[ci]) self(self, child, indent + "  ");
    out += indent + "}\n";
  };
  for (std::size_t r : roots) cluster(cluster, r, "  ");
  for (std::size_t v : top_nodes) out += node_line(v, "  ");
  for (const auto& e : g.edges) {
    std::string attrs = e.wire ? "style=bold, color=\"#3d85c6\"" : "";
    std::string label = delay_label(e);
    if (!e.modes.empty()) {
      std::string modes;
      for (std::size_t m = 0; m < e.modes.size(); ++m)
        if (e.modes[m]) modes += (modes.empty() ? "" : ",") + model.modes[m];
      label += (label.empty() ? "" : "\\n") + std::string("{") + modes + "}";
    }
    if (!label.empty())
      attrs += (attrs.empty() ? "" : ", ") + fmt::format("label={}", quoted(label));
    out += fmt::format("  {} -> {}{};\n", quoted(g.nodes[e.from].id), quoted(g.nodes[e.to].id),
                       attrs.empty() ? "" : " [" + attrs + "]");
  }
  out += "}\n";
  return out;
}

std::string dot_functions(const CompiledModel& model) {
  std::string out = fmt::format("digraph {} {{\n", quoted(model.system + " functions"));
  out += "  rankdir=TB;\n  node [fontname=\"Helvetica\", fontsize=10];\n";
  for (std::size_t f = 0; f < model.functions.size(); ++f) {
    const auto& fn = model.functions[f];
    if (fn.children.empty()) {
      out += fmt::format("  {} [shape=box];\n", quoted(fn.id));
    } else {
      out += fmt::format("  {} [shape=box, style=rounded, xlabel={}];\n", quoted(fn.id),
                         quoted(fn.gate == Gate::all ? "AND" : "OR (V)"));
    }
  }
  for (std::size_t f = 0; f < model.functions.size(); ++f) {
    const auto& fn = model.functions[f];
    for (std::size_t c : fn.children)
      out += fmt::format("  {} -> {};\n", quoted(fn.id), quoted(model.functions[c].id));
    for (std::size_t c : fn.implemented_by) {
      const std::string comp = "component:" + model.components[c].id;
      out += fmt::format("  {} [label={}, shape=component, style=filled, fillcolor=\"#eeeeee\"];\n",
                         quoted(comp), quoted(model.components[c].id));
      out +=
          fmt::format("  {} -> {} [style=dashed, arrowhead=none];\n", quoted(fn.id), quoted(comp));
    }
  }
  out += "}\n";
  return out;
}

std::vector<std::vector<std::size_t>> ambiguity_groups(const CompiledModel& model, std::size_t mode,
                                                       bool include_active) {
  const ModeMatrix& m = model.matrices.at(mode);
  std::vector<std::vector<std::size_t>> rows(model.faults.size());
  for (std::size_t t = 0; t < model.tests.size(); ++t) {
    if (!m.observable[t] || (model.tests[t].active && !include_active)) continue;
    m.cover[t].for_each([&](std::size_t f) { rows[f].push_back(t); });
  }
  std::map<std::vector<std::size_t>, std::vector<std::size_t>> by_row;
  for (std::size_t f = 0; f < model.faults.size(); ++f)
    if (!rows[f].empty()) by_row[rows[f]].push_back(f);
  std::vector<std::vector<std::size_t>> groups;
  for (auto& [row, members] : by_row) groups.push_back(std::move(members));
  std::sort(groups.begin(), groups.end());
  return groups;
}

std::string model_summary(const Compilation& c) {
  const CompiledModel& m = c.model;
  std::size_t active = 0, ports = 0, anomalies = 0, wires = 0;
  for (const auto& t : m.tests) active += t.active ? 1 : 0;
  for (const auto& n : c.graph.nodes) {
    ports += n.kind == GraphNodeKind::in_port || n.kind == GraphNodeKind::out_port ? 1 : 0;
    anomalies += n.kind == GraphNodeKind::anomaly ? 1 : 0;
  }
  for (const auto& e : c.graph.edges) wires += e.wire ? 1 : 0;
  std::size_t procedures = 0;
  for (const auto& r : m.refinements) procedures += r.procedures.size();
  std::string out = fmt::format("model '{}'\n", m.system);
  out += fmt::format(
      "  {} components, {} ports, {} wires, {} faults, {} anomalies, {} tests ({} active), {} "
      "effects, {} propagation edges\n",
      m.components.size(), ports, wires, m.faults.size(), anomalies, m.tests.size(), active,
      c.graph.effects.size(), c.graph.edges.size() - wires);
  out += fmt::format(
      "  {} functions, {} variables, {} impacts, {} refinements ({} procedures), {} "
      "recoveries\n",
      m.functions.size(), m.variables.size(), m.impacts.size(), m.refinements.size(), procedures,
      m.recoveries.size());
  std::string modes;
  for (const auto& mode : m.modes) modes += (modes.empty() ? "" : ", ") + mode;
  out += fmt::format("  modes: {} (initial: {})\n", modes, m.modes.front());
  out += "D-matrix per mode (observable tests x faults; faults some test detects):\n";
  for (std::size_t k = 0; k < m.modes.size(); ++k) {
    const auto& mm = m.matrices[k];
    core::Bitset seen(m.faults.size());
    std::size_t observable = 0, passive = 0;
    for (std::size_t t = 0; t < m.tests.size(); ++t) {
      if (!mm.observable[t]) continue;
      ++observable;
      passive += m.tests[t].active ? 0 : 1;
      seen |= mm.cover[t];
    }
    out +=
        fmt::format("  {:<8} {} x {} ({} passive, {} active tests; {} faults detected)\n", mm.mode,
                    observable, m.faults.size(), passive, observable - passive, seen.count());
  }
  out += "Ambiguity groups of the passive tests, and whether the active tests split them:\n";
  bool any = false;
  for (std::size_t k = 0; k < m.modes.size(); ++k) {
    const auto passive = ambiguity_groups(m, k, false);
    const auto all = ambiguity_groups(m, k, true);
    for (const auto& g : passive) {
      if (g.size() < 2) continue;
      any = true;
      std::string names;
      for (std::size_t f : g) names += (names.empty() ? "" : ", ") + m.faults[f].id;
      // How many groups of the full matrix the members fall into.
      std::size_t parts = 0;
      for (const auto& h : all)
        if (std::any_of(h.begin(), h.end(),
                        [&](std::size_t f) { return std::find(g.begin(), g.end(), f) != g.end(); }))
          ++parts;
      out += fmt::format("  {:<8} {{{}}}: {}\n", m.modes[k], names,
                         parts == g.size() ? "the active tests isolate each fault"
                         : parts > 1       ? fmt::format("the active tests split it into {}", parts)
                                           : std::string("no active test splits it"));
    }
  }
  if (!any) out += "  none\n";
  return out;
}

}  // namespace haven::fml
