// Bitset propagation of single faults through the cause → effect graph, and alarm windows.
#include <algorithm>
#include <cassert>
#include <limits>
#include <queue>

#include "haven/fml/compile.hpp"

namespace haven::fml {

namespace {

// Compressed adjacency of the edges present in one mode.
struct ModeAdjacency {
  std::vector<std::size_t> in_start, in_edge;    // edges into node n: in_edge[in_start[n]..]
  std::vector<std::size_t> out_start, out_edge;  // edges out of node n
};

ModeAdjacency adjacency(const PropagationGraph& g, std::size_t mode) {
  const std::size_t n = g.nodes.size();
  ModeAdjacency a;
  a.in_start.assign(n + 1, 0);
  a.out_start.assign(n + 1, 0);
  for (const auto& e : g.edges) {
    if (!g.edge_in_mode(e, mode)) continue;
    ++a.in_start[e.to + 1];
    ++a.out_start[e.from + 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    a.in_start[i + 1] += a.in_start[i];
    a.out_start[i + 1] += a.out_start[i];
  }
  a.in_edge.resize(a.in_start[n]);
  a.out_edge.resize(a.out_start[n]);
  std::vector<std::size_t> in_fill(a.in_start.begin(), a.in_start.end() - 1);
  std::vector<std::size_t> out_fill(a.out_start.begin(), a.out_start.end() - 1);
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    const auto& e = g.edges[i];
    if (!g.edge_in_mode(e, mode)) continue;
    a.in_edge[in_fill[e.to]++] = i;
    a.out_edge[out_fill[e.from]++] = i;
  }
  return a;
}

// Strongly connected components, iterative Tarjan (models may have 10^5 nodes in a chain, too
// deep for recursion). Returns the components in topological order (causes before effects).
std::vector<std::vector<std::size_t>> components_in_order(const PropagationGraph& g,
                                                          const ModeAdjacency& a) {
  const std::size_t n = g.nodes.size();
  constexpr std::size_t kUnvisited = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> index(n, kUnvisited), low(n, 0);
  std::vector<bool> on_stack(n, false);
  std::vector<std::size_t> stack;
  std::vector<std::pair<std::size_t, std::size_t>> call;  // (node, next out-edge position)
  std::vector<std::vector<std::size_t>> sccs;
  std::size_t counter = 0;
  for (std::size_t root = 0; root < n; ++root) {
    if (index[root] != kUnvisited) continue;
    call.emplace_back(root, a.out_start[root]);
    index[root] = low[root] = counter++;
    stack.push_back(root);
    on_stack[root] = true;
    while (!call.empty()) {
      auto& [v, pos] = call.back();
      if (pos < a.out_start[v + 1]) {
        const std::size_t w = g.edges[a.out_edge[pos++]].to;
        if (index[w] == kUnvisited) {
          index[w] = low[w] = counter++;
          stack.push_back(w);
          on_stack[w] = true;
          call.emplace_back(w, a.out_start[w]);
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      const std::size_t done = v;
      call.pop_back();
      if (!call.empty()) low[call.back().first] = std::min(low[call.back().first], low[done]);
      if (low[done] == index[done]) {
        std::vector<std::size_t> scc;
        std::size_t w;
        do {
          w = stack.back();
          stack.pop_back();
          on_stack[w] = false;
          scc.push_back(w);
        } while (w != done);
        std::sort(scc.begin(), scc.end());
        sccs.push_back(std::move(scc));
      }
    }
  }
  // Tarjan finishes a component after every component it reaches: reverse for causes first.
  std::reverse(sccs.begin(), sccs.end());
  return sccs;
}

}  // namespace

std::vector<core::Bitset> propagate(const PropagationGraph& g, std::size_t mode, bool keep_all) {
  const std::size_t n = g.nodes.size();
  const std::size_t fault_count = g.fault_nodes.size();
  const ModeAdjacency a = adjacency(g, mode);
  const auto sccs = components_in_order(g, a);

  std::vector<std::size_t> scc_of(n);
  for (std::size_t s = 0; s < sccs.size(); ++s)
    for (std::size_t v : sccs[s]) scc_of[v] = s;

  // A size-0 bitset stands for the empty set: most nodes of a large model are never touched by
  // most faults, and sets are released once every consumer has read them.
  std::vector<core::Bitset> value(n);
  std::vector<std::size_t> pending_readers(n, 0);
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t p = a.out_start[v]; p < a.out_start[v + 1]; ++p)
      if (scc_of[g.edges[a.out_edge[p]].to] != scc_of[v]) ++pending_readers[v];
  auto keep = [&](std::size_t v) {
    return keep_all || g.nodes[v].kind == GraphNodeKind::test ||
           g.nodes[v].kind == GraphNodeKind::effect;
  };

  auto evaluate = [&](std::size_t v) {
    const GraphNode& node = g.nodes[v];
    core::Bitset out(fault_count);
    if (node.kind == GraphNodeKind::fault) {
      out.set(node.item);
      return out;
    }
    const std::size_t begin = a.in_start[v], end = a.in_start[v + 1];
    if (begin == end) return out;
    if (node.gate == Gate::any) {
      for (std::size_t p = begin; p < end; ++p) {
        const std::size_t src = g.edges[a.in_edge[p]].from;
        if (g.nodes[src].kind == GraphNodeKind::fault) {
          out.set(g.nodes[src].item);
        } else if (value[src].size() != 0) {
          out |= value[src];
        }
      }
      return out;
    }
    // AND: the intersection of the causes' sets; a fault cause contributes a singleton.
    bool universe = true;
    std::size_t single_fault = kNone;
    for (std::size_t p = begin; p < end; ++p) {
      const std::size_t src = g.edges[a.in_edge[p]].from;
      if (g.nodes[src].kind == GraphNodeKind::fault) {
        const std::size_t f = g.nodes[src].item;
        if (single_fault != kNone && single_fault != f) return core::Bitset(fault_count);
        single_fault = f;
        continue;
      }
      if (value[src].size() == 0) return core::Bitset(fault_count);
      if (universe) {
        out = value[src];
        universe = false;
      } else {
        out &= value[src];
      }
    }
    if (single_fault != kNone) {
      const bool in = universe || out.test(single_fault);
      out = core::Bitset(fault_count);
      if (in) out.set(single_fault);
    }
    return out;
  };

  for (const auto& scc : sccs) {
    bool cyclic = scc.size() > 1;
    if (!cyclic) {
      const std::size_t v = scc.front();
      for (std::size_t p = a.out_start[v]; p < a.out_start[v + 1]; ++p)
        if (g.edges[a.out_edge[p]].to == v) cyclic = true;
    }
    if (!cyclic) {
      const std::size_t v = scc.front();
      if (g.nodes[v].kind != GraphNodeKind::fault) {
        core::Bitset b = evaluate(v);
        if (b.any()) value[v] = std::move(b);
      }
    } else {
      // Kleene iteration from the empty set: the operators are monotone, so this reaches the
      // least fixed point, which is what a single fault alone makes active.
      bool changed = true;
      while (changed) {
        changed = false;
        for (std::size_t v : scc) {
          core::Bitset b = evaluate(v);
          const bool was_empty = value[v].size() == 0;
          if (was_empty ? b.any() : b != value[v]) {
            value[v] = std::move(b);
            changed = true;
          }
        }
      }
    }
    // Release what no later component reads.
    for (std::size_t v : scc) {
      for (std::size_t p = a.in_start[v]; p < a.in_start[v + 1]; ++p) {
        const std::size_t src = g.edges[a.in_edge[p]].from;
        if (scc_of[src] == scc_of[v]) continue;
        if (--pending_readers[src] == 0 && !keep(src)) value[src] = core::Bitset();
      }
    }
  }
  // Fault nodes never held a set (a fault's set is itself); give them one only when asked for
  // everything: 10^5 faults × 10^5 bits would be a gigabyte.
  for (std::size_t v = 0; v < n; ++v)
    if (value[v].size() == 0 && keep(v)) {
      value[v] = core::Bitset(fault_count);
      if (g.nodes[v].kind == GraphNodeKind::fault) value[v].set(g.nodes[v].item);
    }
  return value;
}

std::vector<AlarmWindow> alarm_windows(const PropagationGraph& g, std::size_t mode) {
  const std::size_t n = g.nodes.size();
  const ModeAdjacency a = adjacency(g, mode);
  constexpr double kInf = std::numeric_limits<double>::infinity();

  std::vector<double> time(n, kInf), and_max(n, 0);
  std::vector<std::size_t> and_waiting(n, 0);
  std::vector<bool> done(n, false), touched_flag(n, false);
  std::vector<std::size_t> touched;
  using Entry = std::pair<double, std::size_t>;

  // One Dijkstra-style pass: returns the finalised time per test node reached.
  auto run = [&](std::size_t source, bool use_max,
                 std::vector<std::pair<std::size_t, double>>& hits) {
    for (std::size_t v : touched) {
      time[v] = kInf;
      and_max[v] = 0;
      done[v] = false;
      touched_flag[v] = false;
    }
    touched.clear();
    auto touch = [&](std::size_t v) {
      if (touched_flag[v]) return;
      touched_flag[v] = true;
      touched.push_back(v);
      and_waiting[v] = a.in_start[v + 1] - a.in_start[v];
    };
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
    touch(source);
    time[source] = 0;
    queue.emplace(0.0, source);
    while (!queue.empty()) {
      auto [t, v] = queue.top();
      queue.pop();
      if (done[v]) continue;
      done[v] = true;
      if (g.nodes[v].kind == GraphNodeKind::test) hits.emplace_back(g.nodes[v].item, t);
      for (std::size_t p = a.out_start[v]; p < a.out_start[v + 1]; ++p) {
        const GraphEdge& e = g.edges[a.out_edge[p]];
        const std::size_t w = e.to;
        if (g.nodes[w].kind == GraphNodeKind::fault) continue;
        touch(w);
        if (done[w]) continue;
        const double arrival = t + (use_max ? e.max_s : e.min_s);
        if (g.nodes[w].gate == Gate::any) {
          if (arrival < time[w]) {
            time[w] = arrival;
            queue.emplace(arrival, w);
          } else if (arrival == kInf && time[w] == kInf) {
            time[w] = arrival;
            queue.emplace(arrival, w);
          }
        } else {
          and_max[w] = std::max(and_max[w], arrival);
          if (--and_waiting[w] == 0) {
            time[w] = and_max[w];
            queue.emplace(and_max[w], w);
          }
        }
      }
    }
  };

  std::vector<AlarmWindow> out;
  std::vector<std::pair<std::size_t, double>> early, late;
  for (std::size_t f = 0; f < g.fault_nodes.size(); ++f) {
    early.clear();
    late.clear();
    run(g.fault_nodes[f], false, early);
    run(g.fault_nodes[f], true, late);
    std::sort(early.begin(), early.end());
    std::sort(late.begin(), late.end());
    // Both passes reach the same nodes (reachability does not depend on the delays).
    assert(early.size() == late.size());
    for (std::size_t i = 0; i < early.size(); ++i) {
      const bool observable = g.test_modes[early[i].first][mode];
      if (!observable) continue;
      out.push_back({early[i].first, f, early[i].second,
                     i < late.size() && late[i].first == early[i].first ? late[i].second : kInf});
    }
  }
  std::sort(out.begin(), out.end(), [](const AlarmWindow& x, const AlarmWindow& y) {
    return x.test != y.test ? x.test < y.test : x.fault < y.fault;
  });
  return out;
}

}  // namespace haven::fml
