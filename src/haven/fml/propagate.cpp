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

namespace {

// A set of faults as the window of words [lo, lo + words.size()) of a bitset over all faults,
// trimmed so that its first and last words are non-zero (empty: no words). Faults are numbered
// component by component and propagation is mostly local, so a node's set spans a few words of
// the full width: unions and intersections cost the window, not the model. Canonical, so two
// equal sets have equal representations.
struct FaultWindow {
  using Word = core::Bitset::Word;
  std::size_t lo = 0;
  std::vector<Word> words;

  bool empty() const { return words.empty(); }
  std::size_t hi() const { return lo + words.size(); }
  friend bool operator==(const FaultWindow&, const FaultWindow&) = default;

  static FaultWindow single(std::size_t f) {
    return {f / core::Bitset::kWordBits, {Word{1} << (f % core::Bitset::kWordBits)}};
  }
  bool test(std::size_t f) const {
    const std::size_t w = f / core::Bitset::kWordBits;
    return w >= lo && w < hi() && ((words[w - lo] >> (f % core::Bitset::kWordBits)) & 1U);
  }
  void trim() {
    std::size_t first = 0, last = words.size();
    while (first < last && words[first] == 0) ++first;
    while (last > first && words[last - 1] == 0) --last;
    if (first == last) {
      words.clear();
      lo = 0;
      return;
    }
    words.erase(words.begin() + static_cast<std::ptrdiff_t>(last), words.end());
    words.erase(words.begin(), words.begin() + static_cast<std::ptrdiff_t>(first));
    lo += first;
  }
  core::Bitset to_bitset(std::size_t size) const {
    core::Bitset b(size);
    std::copy(words.begin(), words.end(), b.words() + lo);
    return b;
  }
};

}  // namespace

std::vector<core::Bitset> propagate(const PropagationGraph& g, std::size_t mode, bool keep_all) {
  using Word = core::Bitset::Word;
  const std::size_t n = g.nodes.size();
  const std::size_t fault_count = g.fault_nodes.size();
  const ModeAdjacency a = adjacency(g, mode);
  const auto sccs = components_in_order(g, a);

  std::vector<std::size_t> scc_of(n);
  for (std::size_t s = 0; s < sccs.size(); ++s)
    for (std::size_t v : sccs[s]) scc_of[v] = s;

  // Sets are released once every consumer has read them, so memory follows the frontier of
  // the propagation, not the model.
  std::vector<FaultWindow> value(n);
  std::vector<std::size_t> pending_readers(n, 0);
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t p = a.out_start[v]; p < a.out_start[v + 1]; ++p)
      if (scc_of[g.edges[a.out_edge[p]].to] != scc_of[v]) ++pending_readers[v];
  auto keep = [&](std::size_t v) {
    return keep_all || g.nodes[v].kind == GraphNodeKind::test ||
           g.nodes[v].kind == GraphNodeKind::effect;
  };
  // A fault's set is the singleton of itself; it is never stored.
  auto source = [&](std::size_t src) {
    return g.nodes[src].kind == GraphNodeKind::fault ? FaultWindow::single(g.nodes[src].item)
                                                     : value[src];
  };

  auto evaluate = [&](std::size_t v) {
    const GraphNode& node = g.nodes[v];
    FaultWindow out;
    if (node.kind == GraphNodeKind::fault) return FaultWindow::single(node.item);
    const std::size_t begin = a.in_start[v], end = a.in_start[v + 1];
    if (begin == end) return out;
    if (node.gate == Gate::any) {
      // Union: the window spanning every cause's window.
      std::size_t lo = std::numeric_limits<std::size_t>::max(), hi = 0;
      for (std::size_t p = begin; p < end; ++p) {
        const std::size_t src = g.edges[a.in_edge[p]].from;
        if (g.nodes[src].kind == GraphNodeKind::fault) {
          const std::size_t w = g.nodes[src].item / core::Bitset::kWordBits;
          lo = std::min(lo, w);
          hi = std::max(hi, w + 1);
        } else if (!value[src].empty()) {
          lo = std::min(lo, value[src].lo);
          hi = std::max(hi, value[src].hi());
        }
      }
      if (hi == 0) return out;
      out.lo = lo;
      out.words.assign(hi - lo, 0);
      for (std::size_t p = begin; p < end; ++p) {
        const std::size_t src = g.edges[a.in_edge[p]].from;
        if (g.nodes[src].kind == GraphNodeKind::fault) {
          const std::size_t f = g.nodes[src].item;
          out.words[f / core::Bitset::kWordBits - lo] |= Word{1} << (f % core::Bitset::kWordBits);
        } else {
          const FaultWindow& s = value[src];
          for (std::size_t i = 0; i < s.words.size(); ++i) out.words[s.lo - lo + i] |= s.words[i];
        }
      }
      return out;
    }
    // AND: the intersection of the causes' sets, on the overlap of their windows.
    bool first = true;
    for (std::size_t p = begin; p < end; ++p) {
      const FaultWindow s = source(g.edges[a.in_edge[p]].from);
      if (s.empty()) return FaultWindow{};
      if (first) {
        out = s;
        first = false;
        continue;
      }
      const std::size_t lo = std::max(out.lo, s.lo), hi = std::min(out.hi(), s.hi());
      if (lo >= hi) return FaultWindow{};
      std::vector<Word> words(hi - lo);
      for (std::size_t w = lo; w < hi; ++w)
        words[w - lo] = out.words[w - out.lo] & s.words[w - s.lo];
      out.lo = lo;
      out.words = std::move(words);
      out.trim();
      if (out.empty()) return out;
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
      if (g.nodes[v].kind != GraphNodeKind::fault) value[v] = evaluate(v);
    } else {
      // Kleene iteration from the empty set: the operators are monotone, so this reaches the
      // least fixed point, which is what a single fault alone makes active.
      bool changed = true;
      while (changed) {
        changed = false;
        for (std::size_t v : scc) {
          if (g.nodes[v].kind == GraphNodeKind::fault) continue;
          FaultWindow b = evaluate(v);
          if (b != value[v]) {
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
        if (--pending_readers[src] == 0 && !keep(src)) value[src] = FaultWindow{};
      }
    }
  }
  std::vector<core::Bitset> out(n);
  for (std::size_t v = 0; v < n; ++v) {
    if (!keep(v)) continue;
    out[v] = g.nodes[v].kind == GraphNodeKind::fault
                 ? FaultWindow::single(g.nodes[v].item).to_bitset(fault_count)
                 : value[v].to_bitset(fault_count);
    value[v] = FaultWindow{};
  }
  return out;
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
