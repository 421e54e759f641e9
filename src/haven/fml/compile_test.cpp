// D-matrices, alarm windows and function impacts of small models, derived by hand.
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/fml/load.hpp"

namespace haven::fml {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

Compilation compile_text(const std::string& body, core::Diagnostics* warnings = nullptr,
                         const std::string& modes = "[a, b]") {
  const std::string text = "fml: 1\nsystem: s\nmodes: " + modes + "\n" + body;
  auto r = load_model_text(text, "m.fml.yaml", warnings, IncludeReader{});
  EXPECT_TRUE(r.has_value()) << text << "\n" << (r ? "" : r.error().details.format_all());
  if (!r) return {};
  return std::move(*r);
}

// The faults (by id) that test `test` detects in `mode`.
std::vector<std::string> covered(const Compilation& c, const std::string& test,
                                 const std::string& mode = "a") {
  const std::size_t t = c.model.test_index(test);
  const std::size_t m = c.model.mode_index(mode);
  EXPECT_NE(t, kNone) << test;
  EXPECT_NE(m, kNone) << mode;
  if (t == kNone || m == kNone) return {};
  std::vector<std::string> out;
  c.model.matrices[m].cover[t].for_each(
      [&](std::size_t f) { out.push_back(c.model.faults[f].id); });
  return out;
}

std::vector<std::string> names(const CompiledModel& m, const std::vector<std::size_t>& functions) {
  std::vector<std::string> out;
  for (std::size_t f : functions) out.push_back(m.functions[f].id);
  return out;
}

TEST(FmlCompile, OrGateUnitesItsCauses) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f1, f2, f3]\n"
      "    anomalies: [{id: x, causes: [f1, f2]}]\n"
      "    tests: [{id: t, causes: [x]}, {id: u, causes: [f2]}, {id: v, causes: [x, f3]}]\n");
  EXPECT_THAT(covered(c, "c.t"), ElementsAre("c.f1", "c.f2"));
  EXPECT_THAT(covered(c, "c.u"), ElementsAre("c.f2"));
  EXPECT_THAT(covered(c, "c.v"), ElementsAre("c.f1", "c.f2", "c.f3"));
}

TEST(FmlCompile, AndGateNeedsEveryCauseFromTheSameSingleFault) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f1, f2, f3]\n"
      "    anomalies:\n"
      "      - {id: both, gate: and, causes: [f1, f2]}\n"  // two faults: never alone
      "      - {id: x, causes: [f1]}\n"
      "      - {id: y, causes: [f1]}\n"
      "      - {id: xy, gate: and, causes: [x, y]}\n"  // f1 reaches both inputs
      "      - {id: p, causes: [f1, f2]}\n"
      "      - {id: q, causes: [f2, f3]}\n"
      "      - {id: pq, gate: and, causes: [p, q]}\n"   // only f2 is in both
      "      - {id: pf, gate: and, causes: [p, f2]}\n"  // a fault input: singleton
      "    tests:\n"
      "      - {id: t_both, causes: [both]}\n"
      "      - {id: t_xy, causes: [xy]}\n"
      "      - {id: t_pq, causes: [pq]}\n"
      "      - {id: t_pf, causes: [pf]}\n"
      "      - {id: t_and, gate: and, causes: [p, q]}\n");
  EXPECT_THAT(covered(c, "c.t_both"), IsEmpty());
  EXPECT_THAT(covered(c, "c.t_xy"), ElementsAre("c.f1"));
  EXPECT_THAT(covered(c, "c.t_pq"), ElementsAre("c.f2"));
  EXPECT_THAT(covered(c, "c.t_pf"), ElementsAre("c.f2"));
  EXPECT_THAT(covered(c, "c.t_and"), ElementsAre("c.f2"));
}

TEST(FmlCompile, EdgesExistOnlyInTheirModes) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f, g]\n"
      "    anomalies:\n"
      "      - {id: x, causes: [f], modes: [b]}\n"            // node default: mode b only
      "      - {id: y, causes: [{ref: g, modes: [a]}, f]}\n"  // per-cause override
      "    tests:\n"
      "      - {id: t, causes: [x]}\n"
      "      - {id: u, causes: [y]}\n"
      "      - {id: only_b, causes: [f, g], modes: [b]}\n");
  EXPECT_THAT(covered(c, "c.t", "a"), IsEmpty());
  EXPECT_THAT(covered(c, "c.t", "b"), ElementsAre("c.f"));
  EXPECT_THAT(covered(c, "c.u", "a"), ElementsAre("c.f", "c.g"));
  EXPECT_THAT(covered(c, "c.u", "b"), ElementsAre("c.f"));
  const std::size_t t = c.model.test_index("c.only_b");
  EXPECT_FALSE(c.model.matrices[0].observable[t]);
  EXPECT_TRUE(c.model.matrices[1].observable[t]);
  EXPECT_THAT(covered(c, "c.only_b", "a"), IsEmpty());  // not observable: no claim at all
  EXPECT_THAT(covered(c, "c.only_b", "b"), ElementsAre("c.f", "c.g"));
}

TEST(FmlCompile, WiresCarryFaultsAcrossPortsAndNesting) {
  // sensor.out → (top-level wire) → box.in → (box's own in.) → box.inner.in → inner anomaly →
  // inner.out → (box's out.) box.out → (wire, mode b only) → sink.in → test.
  auto c = compile_text(
      "components:\n"
      "  - id: sensor\n"
      "    ports: {out: [reading]}\n"
      "    faults: [bias]\n"
      "    outputs: [{port: reading, causes: [bias]}]\n"
      "  - id: box\n"
      "    ports: {in: [raw], out: [filtered]}\n"
      "    components:\n"
      "      - id: inner\n"
      "        ports: {in: [x], out: [y]}\n"
      "        faults: [stuck]\n"
      "        anomalies: [{id: wrong, causes: [in.x, stuck]}]\n"
      "        outputs: [{port: y, causes: [wrong]}]\n"
      "    connections:\n"
      "      - {from: in.raw, to: inner.x}\n"
      "      - {from: inner.y, to: out.filtered}\n"
      "  - id: sink\n"
      "    ports: {in: [value]}\n"
      "    faults: [own]\n"
      "    tests: [{id: t, causes: [in.value, own]}, {id: direct, causes: [box.inner.wrong]}]\n"
      "connections:\n"
      "  - {from: sensor.reading, to: box.raw}\n"
      "  - {from: box.filtered, to: sink.value, modes: [b]}\n");
  EXPECT_THAT(covered(c, "sink.t", "a"), ElementsAre("sink.own"));
  EXPECT_THAT(covered(c, "sink.t", "b"), ElementsAre("sensor.bias", "box.inner.stuck", "sink.own"));
  EXPECT_THAT(covered(c, "sink.direct", "a"), ElementsAre("sensor.bias", "box.inner.stuck"));
}

TEST(FmlCompile, CyclesReachTheLeastFixedPoint) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f1, f2, f3]\n"
      "    anomalies:\n"
      "      - {id: a, causes: [f1, b]}\n"  // a ↔ b: both see f1 and f2
      "      - {id: b, causes: [a, f2]}\n"
      "      - {id: s, gate: and, causes: [r, f3]}\n"  // s needs r, r needs s:
      "      - {id: r, causes: [s]}\n"                 // never active (least fixed point)
      "      - {id: x, causes: [f3]}\n"
      "      - {id: p, gate: and, causes: [x, q]}\n"  // p needs q; q has f3 directly
      "      - {id: q, causes: [p, f3]}\n"
      "      - {id: self, causes: [self, f1]}\n"
      "    tests:\n"
      "      - {id: ta, causes: [a]}\n"
      "      - {id: tb, causes: [b]}\n"
      "      - {id: ts, causes: [s]}\n"
      "      - {id: tp, causes: [p]}\n"
      "      - {id: tself, causes: [self]}\n");
  EXPECT_THAT(covered(c, "c.ta"), ElementsAre("c.f1", "c.f2"));
  EXPECT_THAT(covered(c, "c.tb"), ElementsAre("c.f1", "c.f2"));
  EXPECT_THAT(covered(c, "c.ts"), IsEmpty());
  EXPECT_THAT(covered(c, "c.tp"), ElementsAre("c.f3"));
  EXPECT_THAT(covered(c, "c.tself"), ElementsAre("c.f1"));
}

const AlarmWindow* window(const Compilation& c, const std::string& test, const std::string& fault,
                          const std::string& mode = "a") {
  const auto& m = c.model.matrices[c.model.mode_index(mode)];
  for (const auto& w : m.windows)
    if (w.test == c.model.test_index(test) && w.fault == c.model.fault_index(fault)) return &w;
  return nullptr;
}

TEST(FmlCompile, AlarmWindowsComposeDelays) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f, g]\n"
      "    anomalies:\n"
      "      - {id: a, causes: [f], delay_s: [1, 2]}\n"
      "      - {id: b, causes: [f], delay_s: [3, 4]}\n"
      "      - {id: slow, causes: [g], delay_s: [0, .inf]}\n"
      "    tests:\n"
      "      - {id: chain, causes: [a], delay_s: [0.5, 1]}\n"  // 1.5 .. 3
      "      - id: either\n"                                   // first of two
      "        causes: [{ref: a, delay_s: [0.5, 1]}, {ref: f, delay_s: [5, 10]}]\n"
      "      - {id: both, gate: and, causes: [a, b]}\n"  // last of two
      "      - {id: unbounded, causes: [slow]}\n");
  ASSERT_NE(window(c, "c.chain", "c.f"), nullptr);
  EXPECT_DOUBLE_EQ(window(c, "c.chain", "c.f")->earliest_s, 1.5);
  EXPECT_DOUBLE_EQ(window(c, "c.chain", "c.f")->latest_s, 3.0);
  EXPECT_DOUBLE_EQ(window(c, "c.either", "c.f")->earliest_s, 1.5);
  EXPECT_DOUBLE_EQ(window(c, "c.either", "c.f")->latest_s, 3.0);
  EXPECT_DOUBLE_EQ(window(c, "c.both", "c.f")->earliest_s, 3.0);
  EXPECT_DOUBLE_EQ(window(c, "c.both", "c.f")->latest_s, 4.0);
  EXPECT_EQ(window(c, "c.chain", "c.g"), nullptr);
  ASSERT_NE(window(c, "c.unbounded", "c.g"), nullptr);
  EXPECT_EQ(window(c, "c.unbounded", "c.g")->latest_s, std::numeric_limits<double>::infinity());
}

TEST(FmlCompile, WindowsExistExactlyForCoverBits) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f1, f2, f3]\n"
      "    anomalies: [{id: a, causes: [f1, b], delay_s: [1, 1]}, {id: b, causes: [a, f2]},"
      " {id: n, gate: and, causes: [a, f3]}]\n"
      "    tests: [{id: t, causes: [a]}, {id: u, causes: [n]}, {id: v, causes: [b], modes: "
      "[b]}]\n");
  for (const auto& m : c.model.matrices) {
    std::size_t bits = 0;
    for (std::size_t t = 0; t < c.model.tests.size(); ++t) bits += m.cover[t].count();
    EXPECT_EQ(m.windows.size(), bits) << m.mode;
    for (const auto& w : m.windows) EXPECT_TRUE(m.cover[w.test].test(w.fault));
  }
}

TEST(FmlCompile, FunctionsLostAndDegradedThroughTheTree) {
  auto c = compile_text(
      "components:\n"
      "  - id: c1\n"
      "    faults: [f]\n"
      "    components: [{id: sub, faults: [deep]}]\n"
      "  - id: c2\n"
      "    faults: [f]\n"
      "  - id: c3\n"
      "    faults: [f, {id: minor, partial: true}, {id: shaky, partial: true}]\n"
      "    effects: [{id: e, function: x, impact: degraded, causes: [shaky]}]\n"
      "functions:\n"
      "  - {id: root, all: [x, y]}\n"
      "  - {id: x, implemented_by: [c3]}\n"
      "  - {id: y, any: [y1, y2]}\n"
      "  - {id: y1, implemented_by: [c1]}\n"
      "  - {id: y2, implemented_by: [c2]}\n");
  const auto& m = c.model;
  auto lost = [&](const std::string& f) {
    return names(m, m.fault_functions[m.fault_index(f)].lost);
  };
  auto degraded = [&](const std::string& f) {
    return names(m, m.fault_functions[m.fault_index(f)].degraded);
  };
  // One of two OR branches lost: the OR and everything above it degraded.
  EXPECT_THAT(lost("c1.f"), ElementsAre("y1"));
  EXPECT_THAT(degraded("c1.f"), ElementsAre("root", "y"));
  // A fault of a sub-component counts for the component that implements the function.
  EXPECT_THAT(lost("c1.sub.deep"), ElementsAre("y1"));
  // An AND child lost: the AND lost.
  EXPECT_THAT(lost("c3.f"), ElementsAre("root", "x"));
  EXPECT_THAT(degraded("c3.f"), IsEmpty());
  // A partial fault takes away only what its effects say.
  EXPECT_THAT(lost("c3.minor"), IsEmpty());
  EXPECT_THAT(degraded("c3.minor"), IsEmpty());
  EXPECT_THAT(lost("c3.shaky"), IsEmpty());
  EXPECT_THAT(degraded("c3.shaky"), ElementsAre("root", "x"));
}

TEST(FmlCompile, ReachedEffectsTakeFunctionsAway) {
  auto c = compile_text(
      "components:\n"
      "  - id: s\n"
      "    ports: {out: [o]}\n"
      "    faults: [{id: f, partial: true}]\n"
      "    outputs: [{port: o, causes: [f]}]\n"
      "  - id: n\n"
      "    ports: {in: [i]}\n"
      "    effects: [{id: e, function: g, causes: [in.i]}]\n"
      "connections: [{from: s.o, to: n.i, modes: [b]}]\n"
      "functions: [{id: g}]\n");
  // The effect is reached in mode b only; the table is mode-independent, so it counts.
  EXPECT_THAT(names(c.model, c.model.fault_functions[0].lost), ElementsAre("g"));
}

TEST(FmlCompile, SoundnessWarnings) {
  core::Diagnostics w;
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f, g, h, quiet, {id: late}]\n"
      "    anomalies: [{id: a, causes: [f, g]}, {id: nothing, gate: and, causes: [f, g]},"
      " {id: slow, causes: [late], delay_s: [1, .inf]}]\n"
      "    tests:\n"
      "      - {id: t, causes: [a]}\n"
      "      - {id: never, causes: [nothing]}\n"
      "      - {id: ad, causes: [h], active: true}\n"
      "      - {id: tl, causes: [slow]}\n",
      &w);
  const std::string all = w.format_all();
  EXPECT_THAT(all, HasSubstr("m.fml.yaml:6:23: warning: fault 'c.quiet' reaches no test in any "
                             "mode: it is undetectable"));
  EXPECT_THAT(all, HasSubstr("warning: test 'c.never' can never fail"));
  EXPECT_THAT(all, HasSubstr("faults 'c.f', 'c.g' have identical D-matrix rows in modes a, b"));
  EXPECT_THAT(all, HasSubstr("warning: active test 'c.ad' is enabled by no procedure"));
  EXPECT_THAT(all, HasSubstr("warning: test 'c.tl' can pass while 'c.late' is present (modes: a, "
                             "b): its alarm has no latest time"));
  EXPECT_EQ(w.error_count(), 0U);
}

TEST(FmlCompile, ProcedureThatCannotSplitItsGroupIsWarned) {
  core::Diagnostics w;
  compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f, g]\n"
      "    tests: [{id: t, causes: [f, g]}, {id: ad, causes: [f, g], active: true}]\n"
      "refinements:\n"
      "  - group: [c.f, c.g]\n"
      "    procedures: [{id: useless, enables: [c.ad]}]\n",
      &w);
  EXPECT_THAT(w.format_all(), HasSubstr("procedure 'useless' cannot split its group"));
}

TEST(FmlCompile, IdenticalModesShareOnePropagationButKeepTheirOwnMatrix) {
  auto c = compile_text(
      "components:\n"
      "  - id: c\n"
      "    faults: [f]\n"
      "    tests: [{id: t, causes: [f]}, {id: u, causes: [f], modes: [z]}]\n",
      nullptr, "[x, y, z]");
  ASSERT_EQ(c.model.matrices.size(), 3U);
  EXPECT_EQ(c.model.matrices[1].mode, "y");
  EXPECT_EQ(c.model.matrices[0].cover, c.model.matrices[1].cover);
  EXPECT_THAT(covered(c, "c.u", "z"), ElementsAre("c.f"));
  EXPECT_THAT(covered(c, "c.u", "x"), IsEmpty());
}

}  // namespace
}  // namespace haven::fml
