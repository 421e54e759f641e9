// Property: on random propagation graphs (AND and OR nodes, cycles, mode-dependent edges), the
// bitset D-matrix equals a brute-force single-fault simulation, and the alarm windows equal a
// brute-force fixed point over firing times. The oracles below share no code with propagate.cpp.
#include <limits>

#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include "haven/fml/compile.hpp"

namespace haven::fml {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct RandomGraph {
  PropagationGraph graph;
};

PropagationGraph random_graph() {
  PropagationGraph g;
  g.mode_count = 2;
  const std::size_t faults = *rc::gen::inRange<std::size_t>(1, 6);
  const std::size_t others = *rc::gen::inRange<std::size_t>(1, 12);
  for (std::size_t f = 0; f < faults; ++f) {
    g.nodes.push_back({"f" + std::to_string(f), GraphNodeKind::fault, Gate::any, kNone, f, {}});
    g.fault_nodes.push_back(f);
  }
  std::size_t tests = 0;
  for (std::size_t i = 0; i < others; ++i) {
    const bool is_test = *rc::gen::arbitrary<bool>();
    const Gate gate = *rc::gen::element(Gate::any, Gate::any, Gate::all);
    g.nodes.push_back({"n" + std::to_string(i),
                       is_test ? GraphNodeKind::test : GraphNodeKind::anomaly,
                       gate,
                       kNone,
                       is_test ? tests : kNone,
                       {}});
    if (is_test) {
      g.test_nodes.push_back(g.nodes.size() - 1);
      g.test_modes.push_back({true, true});
      ++tests;
    }
  }
  const std::size_t edges = *rc::gen::inRange<std::size_t>(0, 3 * (faults + others));
  for (std::size_t e = 0; e < edges; ++e) {
    GraphEdge edge;
    edge.from = *rc::gen::inRange<std::size_t>(0, g.nodes.size());
    edge.to = *rc::gen::inRange<std::size_t>(faults, g.nodes.size());  // faults have no causes
    edge.min_s = *rc::gen::inRange(0, 4);
    edge.max_s = edge.min_s + *rc::gen::inRange(0, 4);
    switch (*rc::gen::inRange(0, 4)) {
      case 0: edge.modes = {true, false}; break;
      case 1: edge.modes = {false, true}; break;
      default: break;  // every mode
    }
    g.edges.push_back(edge);
  }
  return g;
}

bool in_mode(const GraphEdge& e, std::size_t mode) { return e.modes.empty() || e.modes[mode]; }

// Fault f alone, mode m: which nodes are active? Kleene iteration of the boolean equations.
std::vector<bool> simulate(const PropagationGraph& g, std::size_t f, std::size_t mode) {
  std::vector<bool> active(g.nodes.size(), false);
  active[g.fault_nodes[f]] = true;
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t v = 0; v < g.nodes.size(); ++v) {
      if (g.nodes[v].kind == GraphNodeKind::fault) continue;
      bool any = false, all = true, has_cause = false;
      for (const auto& e : g.edges) {
        if (e.to != v || !in_mode(e, mode)) continue;
        has_cause = true;
        any = any || active[e.from];
        all = all && active[e.from];
      }
      const bool now = g.nodes[v].gate == Gate::any ? any : (has_cause && all);
      if (now && !active[v]) {
        active[v] = true;
        changed = true;
      }
    }
  }
  return active;
}

// First-firing times of every node for fault f: iterate t(v) = min (OR) / max (AND) over
// causes of t(cause) + delay, from +inf down to the fixed point.
std::vector<double> times(const PropagationGraph& g, std::size_t f, std::size_t mode, bool latest) {
  std::vector<double> t(g.nodes.size(), kInf);
  t[g.fault_nodes[f]] = 0;
  for (std::size_t round = 0; round < 4 * g.nodes.size() + 4; ++round) {
    for (std::size_t v = 0; v < g.nodes.size(); ++v) {
      if (g.nodes[v].kind == GraphNodeKind::fault) continue;
      double best = g.nodes[v].gate == Gate::any ? kInf : 0;
      bool has_cause = false;
      for (const auto& e : g.edges) {
        if (e.to != v || !in_mode(e, mode)) continue;
        has_cause = true;
        const double arrival = t[e.from] + (latest ? e.max_s : e.min_s);
        best = g.nodes[v].gate == Gate::any ? std::min(best, arrival) : std::max(best, arrival);
      }
      t[v] = has_cause ? best : kInf;
    }
  }
  return t;
}

RC_GTEST_PROP(FmlPropagation, BitsetMatrixEqualsSingleFaultSimulation, ()) {
  const PropagationGraph g = random_graph();
  for (std::size_t mode = 0; mode < 2; ++mode) {
    const auto sets = propagate(g, mode, true);
    const auto kept = propagate(g, mode, false);
    for (std::size_t f = 0; f < g.fault_nodes.size(); ++f) {
      const auto active = simulate(g, f, mode);
      for (std::size_t v = 0; v < g.nodes.size(); ++v) {
        RC_ASSERT(sets[v].size() == g.fault_nodes.size());
        RC_ASSERT(sets[v].test(f) == active[v]);
        if (g.nodes[v].kind == GraphNodeKind::test) RC_ASSERT(kept[v] == sets[v]);
      }
    }
  }
}

RC_GTEST_PROP(FmlPropagation, AlarmWindowsEqualFixedPointOfFiringTimes, ()) {
  const PropagationGraph g = random_graph();
  for (std::size_t mode = 0; mode < 2; ++mode) {
    const auto windows = alarm_windows(g, mode);
    std::size_t expected_count = 0;
    for (std::size_t f = 0; f < g.fault_nodes.size(); ++f) {
      const auto early = times(g, f, mode, false);
      const auto late = times(g, f, mode, true);
      const auto active = simulate(g, f, mode);
      for (std::size_t t = 0; t < g.test_nodes.size(); ++t) {
        const std::size_t v = g.test_nodes[t];
        // A node fires in finite time exactly when the fault makes it active.
        RC_ASSERT((early[v] < kInf) == active[v]);
        const AlarmWindow* w = nullptr;
        for (const auto& x : windows)
          if (x.test == t && x.fault == f) w = &x;
        RC_ASSERT((w != nullptr) == active[v]);
        if (!w) continue;
        ++expected_count;
        RC_ASSERT(w->earliest_s == early[v]);
        RC_ASSERT(w->latest_s == late[v]);
      }
    }
    RC_ASSERT(windows.size() == expected_count);
  }
}

TEST(FmlPropagation, LongChainNeedsNoRecursion) {
  // 200,000 nodes in one chain: an iterative SCC pass, not a recursive one.
  PropagationGraph g;
  g.mode_count = 1;
  g.nodes.push_back({"f", GraphNodeKind::fault, Gate::any, kNone, 0, {}});
  g.fault_nodes.push_back(0);
  const std::size_t n = 200'000;
  for (std::size_t i = 1; i <= n; ++i) {
    g.nodes.push_back({"a",
                       i == n ? GraphNodeKind::test : GraphNodeKind::anomaly,
                       Gate::any,
                       kNone,
                       i == n ? 0 : kNone,
                       {}});
    g.edges.push_back({i - 1, i, 0, 1, {}, false});
  }
  g.test_nodes.push_back(n);
  g.test_modes.push_back({true});
  const auto sets = propagate(g, 0, false);
  EXPECT_TRUE(sets[n].test(0));
  const auto w = alarm_windows(g, 0);
  ASSERT_EQ(w.size(), 1U);
  EXPECT_DOUBLE_EQ(w[0].latest_s, static_cast<double>(n));
}

}  // namespace
}  // namespace haven::fml
