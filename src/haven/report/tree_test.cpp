#include "haven/report/tree.hpp"

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/report/test_support.hpp"

namespace haven::report {
namespace {

using ::testing::HasSubstr;

using test::count;

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t len = c < 0x80         ? 1
                            : (c >> 5) == 6  ? 2
                            : (c >> 4) == 14 ? 3
                            : (c >> 3) == 30 ? 4
                                             : 0;
    if (len == 0 || i + len > s.size()) return false;
    for (std::size_t k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return false;
    i += len;
  }
  return true;
}

// A trace of `parents.size() + 1` nodes: node i + 1 has parent parents[i] (< i + 1).
planning::Trace random_trace(const std::vector<std::size_t>& parents) {
  planning::Trace t;
  t.nodes.push_back({});
  for (std::size_t i = 0; i < parents.size(); ++i) {
    planning::TraceNode n;
    n.id = i + 1;
    n.parent = parents[i];
    n.depth = t.nodes[parents[i]].depth + 1;
    n.schema = i % 2 ? "FP" : "DA";
    n.verdict = i % 3 ? planning::Verdict::rejected : planning::Verdict::accepted;
    t.nodes.push_back(n);
  }
  return t;
}

// Every drawn node is a box, every drawn non-root node has one edge from its parent, and an
// edge always goes down one row; over the cap, the first nodes are drawn and the rest counted.
RC_GTEST_PROP(Tree, DrawsEveryNodeUnderTheCapAndCountsTheRest, ()) {
  const auto n = *rc::gen::inRange<std::size_t>(0, 60);
  std::vector<std::size_t> parents;
  for (std::size_t i = 0; i < n; ++i) parents.push_back(*rc::gen::inRange<std::size_t>(0, i + 1));
  const auto cap = *rc::gen::inRange<std::size_t>(1, 80);
  const auto trace = random_trace(parents);
  const auto tree = draw_tree(trace, cap);
  const std::size_t expected = std::min(cap, trace.nodes.size());
  RC_ASSERT(tree.drawn == expected);
  RC_ASSERT(tree.left_out == trace.nodes.size() - expected);
  RC_ASSERT(count(tree.svg, "rx=\"4\"") == expected);
  RC_ASSERT(count(tree.svg, "<line ") == expected - 1);
  for (const auto& e : test::elements(tree.svg, "line"))
    RC_ASSERT(test::number(e.open, "y2") > test::number(e.open, "y1"));
  for (std::size_t i = 0; i < expected; ++i)
    RC_ASSERT(tree.svg.find(">#" + std::to_string(i) + " ") != std::string::npos);
}

TEST(Tree, NodesCarryVerdictColoursAndReasons) {
  const auto d = test::decision_with_routes();
  const auto tree = draw_tree(d.trace, 10);
  EXPECT_EQ(tree.drawn, 4u);
  EXPECT_THAT(tree.svg, HasSubstr("reserved_volume: crosses UAS &lt;2&gt;"));
  EXPECT_THAT(tree.svg, HasSubstr("stroke=\"#00a000\" stroke-width=\"2.5\""));  // chosen, bold
  EXPECT_THAT(tree.svg, HasSubstr("stroke-dasharray=\"4 3\""));                 // not applicable
  EXPECT_THAT(tree.svg, HasSubstr(">EAST<"));
  EXPECT_THAT(tree.svg, HasSubstr(">no_recovery<"));
}

TEST(Tree, AnOrphanIsLeftOutNotDrawnAtTheTop) {
  planning::Trace t = random_trace({0, 0});
  planning::TraceNode orphan;
  orphan.id = 7;
  orphan.parent = 5;  // not in the trace
  t.nodes.push_back(orphan);
  const auto tree = draw_tree(t, 100);
  EXPECT_EQ(tree.drawn, 3u);
  EXPECT_EQ(tree.left_out, 1u);
}

TEST(Tree, LongArgumentsAreClippedAtACharacterBoundary) {
  planning::Trace t;
  planning::TraceNode root;
  root.args = {{"site", "Ü-site-with-a-very-long-name-ÄÖÜÄÖÜ"}};
  t.nodes.push_back(root);
  const auto tree = draw_tree(t, 5);
  EXPECT_THAT(tree.svg, HasSubstr("…"));
  EXPECT_TRUE(valid_utf8(tree.svg));
}

}  // namespace
}  // namespace haven::report
