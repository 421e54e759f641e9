// The spec parser: what it accepts, and a located, named error for each malformed spec.
#include "haven/monitor/parse.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::monitor {
namespace {

TEST(SpecParser, ReadsEverySectionOfTheSubset) {
  auto spec = parse_spec(
      "-- a comment\n"
      "INPUT\n  a, b: bool;\n  x: float stale 3;\n  n: int;\n"
      "DEFINE\n  m := abs(x - 2) * 3 + n / 2;\n  both := a && b;\n"
      "WATCHPOINTS\n  hot: m > 10;\n"
      "ACTIONPOINTS\n  alarm: hot || !both persist 2;\n"
      "FTSPEC\n  g: G[0,5] (a -> F[2] b);\n  (a U[1,3] b) R[0,2] both;\n"
      "PTSPEC\n  h: H[2,4] a xor O[3] (b <-> a) && (a S[0,2] b) || (a T[1,1] b);\n"
      "  p: prev(0, x) < x && TAU >= 2 && movavg(x, 3) > 1 && hyst(x, 1, 2) && rate(x) > 0;\n"
      "TESTS\n  t.g: g;\n  t.alarm: alarm latch;\n  t.h: h while both;\n",
      "ok.mon");
  ASSERT_TRUE(spec.has_value()) << spec.error().details.format_all();
  EXPECT_EQ(spec->inputs.size(), 4u);
  EXPECT_EQ(spec->inputs[2].stale_after_steps, 3);
  EXPECT_EQ(spec->inputs[3].type, SignalType::integer);
  ASSERT_EQ(spec->formulas.size(), 4u);
  EXPECT_EQ(spec->formulas[0].label, "g");
  EXPECT_EQ(spec->formulas[1].label, "1");  // unlabelled: its index, as R2U2 numbers them
  EXPECT_EQ(spec->formulas[1].expr->op, Op::release);
  EXPECT_TRUE(spec->formulas[2].past_section);
  EXPECT_EQ(spec->actionpoints[0].persist, 2u);
  ASSERT_EQ(spec->bindings.size(), 3u);
  EXPECT_EQ(spec->bindings[1].kind, SourceKind::actionpoint);
  EXPECT_TRUE(spec->bindings[1].latch);
  EXPECT_EQ(spec->bindings[2].enable_name, "both");
}

TEST(SpecParser, BindsTighterForTemporalThanBooleanOperators) {
  auto spec = parse_spec("INPUT a, b, c: bool;\nFTSPEC G[0,2] a && b U[0,1] c -> a;\n", "p.mon");
  ASSERT_TRUE(spec.has_value());
  const Expr& top = *spec->formulas[0].expr;
  ASSERT_EQ(top.op, Op::implies);
  ASSERT_EQ(top.args[0]->op, Op::and_op);
  EXPECT_EQ(top.args[0]->args[0]->op, Op::always);
  EXPECT_EQ(top.args[0]->args[1]->op, Op::until);
}

TEST(SpecParser, IntervalWithOneBoundStartsAtZero) {
  auto spec = parse_spec("INPUT a: bool;\nPTSPEC O[3] a;\n", "p.mon");
  ASSERT_TRUE(spec.has_value());
  EXPECT_EQ(spec->formulas[0].expr->lo, 0u);
  EXPECT_EQ(spec->formulas[0].expr->hi, 3u);
}

// Nesting is bounded (kMaxExpressionDepth), so that no specification exhausts the stack of the
// parser or of the engine's compiler: at the bound it parses; one deeper is a located error, for
// operators and parentheses alike; and a very deep one (100,000 levels) is the same error.
TEST(SpecParser, NestingIsBoundedWithALocatedError) {
  auto chain = [](int n, const char* open, const char* close) {
    std::string s;
    for (int i = 0; i < n; ++i) s += open;
    s += "a";
    for (int i = 0; i < n; ++i) s += close;
    return "INPUT a: bool;\nFTSPEC " + s + ";\n";
  };
  // unary() counts the formula itself once: the bound is the operators (or parentheses) plus 1.
  const int inside = kMaxExpressionDepth - 1;
  for (auto [open, close] : {std::pair{"G[0,2] ", ""}, std::pair{"(", ")"}, std::pair{"!", ""}}) {
    auto ok = parse_spec(chain(inside, open, close), "n.mon");
    EXPECT_TRUE(ok.has_value()) << open << " " << ok.error().details.format_all();
    for (int n : {inside + 1, 100000}) {
      auto deep = parse_spec(chain(n, open, close), "n.mon");
      ASSERT_FALSE(deep.has_value()) << open << " " << n;
      ASSERT_FALSE(deep.error().details.items().empty());
      const auto& first = deep.error().details.items().front();
      EXPECT_NE(first.message.find("nests deeper than"), std::string::npos) << first.message;
      EXPECT_EQ(first.location.line, 2u);
      EXPECT_GT(first.location.column, 8u);
    }
  }
  // Macros nest what the text does not: each one a level on the one before.
  std::string macros = "INPUT a: bool;\nDEFINE m0 := G[0,2] a;\n";
  for (int i = 1; i < kMaxExpressionDepth + 5; ++i)
    macros += fmt::format("DEFINE m{} := G[0,2] m{};\n", i, i - 1);
  auto deep = parse_spec(macros + fmt::format("FTSPEC m{};\n", kMaxExpressionDepth + 4), "m.mon");
  ASSERT_FALSE(deep.has_value());
  EXPECT_NE(deep.error().details.format_all().find("nests deeper than"), std::string::npos);
  auto ok = parse_spec(
      macros.substr(0, macros.find(fmt::format("DEFINE m{} ", kMaxExpressionDepth - 1))) +
          fmt::format("FTSPEC m{};\n", kMaxExpressionDepth - 2),
      "m.mon");
  EXPECT_TRUE(ok.has_value()) << ok.error().details.format_all();
}

struct Malformed {
  const char* name;
  const char* text;
  std::uint32_t line, column;
  const char* message;  // a part of the first error's message or hint
};

const Malformed kMalformed[] = {
    {"missing semicolon", "INPUT a: bool\nFTSPEC a;\n", 2, 1, "expected ';'"},
    {"unknown type", "INPUT a: double;\nFTSPEC a;\n", 1, 10, "unknown type 'double'"},
    {"uint refused", "INPUT a: uint;\nFTSPEC a > 1;\n", 1, 10, "'uint'"},
    {"unknown signal with suggestion", "INPUT alt_m: float;\nFTSPEC alt_n > 2;\n", 2, 8,
     "did you mean 'alt_m'"},
    {"interval missing", "INPUT a: bool;\nFTSPEC G a;\n", 2, 10, "needs an interval"},
    {"empty interval", "INPUT a: bool;\nFTSPEC G[5,2] a;\n", 2, 10, "empty interval"},
    {"fractional bound", "INPUT a: bool;\nFTSPEC F[0,2.5] a;\n", 2, 12, "whole number"},
    {"bound too large", "INPUT a: bool;\nFTSPEC F[0,5000000] a;\n", 2, 12, "larger than"},
    {"future in PTSPEC", "INPUT a: bool;\nPTSPEC H[2] F[1] a;\n", 2, 13,
     "future-time operator 'F'"},
    {"STRUCT section", "STRUCT\n  s: { a: bool; };\nINPUT a: bool;\nFTSPEC a;\n", 1, 1, "structs"},
    {"ATOMIC section", "INPUT x: float;\nATOMIC\n  a0 := x > 1;\nFTSPEC x > 2;\n", 2, 1,
     "atomic-checker"},
    {"set aggregation", "INPUT a: bool;\nFTSPEC foreach(a);\n", 2, 8, "'foreach'"},
    {"bitwise and", "INPUT a, b: bool;\nFTSPEC a & b;\n", 2, 10, "bitwise '&'"},
    {"contract", "INPUT a, b: bool;\nFTSPEC c: a => b;\n", 2, 13, "contracts"},
    {"struct member", "INPUT a: bool;\nFTSPEC s.a;\n", 2, 8, "struct member access"},
    {"macro with =", "INPUT a: bool;\nDEFINE m = a;\nFTSPEC m;\n", 2, 10, "':='"},
    {"formula is a number", "INPUT x: float;\nFTSPEC x + 1;\n", 2, 10, "must be boolean"},
    {"boolean in arithmetic", "INPUT a: bool; x: float;\nFTSPEC a + x > 1;\n", 2, 8,
     "needs a number operand"},
    {"number in logic", "INPUT x: float;\nFTSPEC x && true;\n", 2, 8, "needs a boolean operand"},
    {"duplicate signal", "INPUT a: bool;\n  a: float;\nFTSPEC a > 1;\n", 2, 3, "already declared"},
    {"duplicate label", "INPUT a: bool;\nFTSPEC f: a;\n  f: !a;\n", 3, 3, "already declared"},
    {"no section", "a: bool;\n", 1, 1, "expected a section keyword"},
    {"unknown function", "INPUT x: float;\nFTSPEC movag(x, 3) > 1;\n", 2, 8,
     "did you mean 'movavg'"},
    {"filter arity", "INPUT x: float;\nFTSPEC movavg(x) > 1;\n", 2, 8, "takes 2 arguments"},
    {"filter parameter not constant", "INPUT x, y: float;\nFTSPEC movavg(x, y) > 1;\n", 2, 18,
     "constant number"},
    {"bad filter parameter", "INPUT x: float;\nFTSPEC hyst(x, 3, 1);\n", 2, 8, "must be below"},
    {"temporal in watchpoint", "INPUT a: bool;\nWATCHPOINTS w: H[2] a;\n", 2, 16,
     "temporal operator 'H' in a watchpoint"},
    {"persist zero", "INPUT a: bool;\nACTIONPOINTS ap: a persist 0;\n", 2, 28, "persist"},
    {"test bound to unknown formula", "INPUT a: bool;\nFTSPEC ok_f: a;\nTESTS\n  t.x: ok_g;\n", 4,
     8, "did you mean 'ok_f'"},
    {"test bound to a signal", "INPUT a: bool;\nFTSPEC f: a;\nTESTS\n  t.x: a;\n", 4, 8,
     "is a signal"},
    {"test bound twice", "INPUT a: bool;\nFTSPEC f: a;\nTESTS\n  t.x: f;\n  t.x: f;\n", 5, 3,
     "already bound"},
    {"while on a number", "INPUT a: bool; x: float;\nFTSPEC f: a;\nTESTS\n  t.x: f while x;\n", 4,
     16, "must be a boolean"},
    {"chained comparison", "INPUT x: float;\nFTSPEC 0 < x < 2;\n", 2, 14, "do not chain"},
    {"unexpected character", "INPUT a: bool;\nFTSPEC a $ a;\n", 2, 10, "unexpected character"},
    {"reserved name", "INPUT G: bool;\nFTSPEC G;\n", 1, 7, "reserved"},
    {"unclosed parenthesis", "INPUT a: bool;\nFTSPEC (a && a;\n", 2, 15, "expected ')'"},
    {"next operator", "INPUT a: bool;\nFTSPEC X a;\n", 2, 8, "next operator"},
    {"formula referenced", "INPUT a: bool;\nFTSPEC f: a;\n  g: f;\n", 3, 6, "formula label"},
    {"empty spec", "INPUT a: bool;\n", 1, 1, "no formulas"},
    {"misplaced U", "INPUT a: bool;\nFTSPEC U[0,2] a;\n", 2, 8, "misplaced"},
};

class MalformedSpec : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedSpec, IsRefusedWithALocatedNamedError) {
  const Malformed& m = GetParam();
  auto spec = parse_spec(m.text, "bad.mon");
  ASSERT_FALSE(spec.has_value()) << m.name;
  EXPECT_EQ(spec.error().kind, core::ErrorKind::parse);
  const auto& items = spec.error().details.items();
  ASSERT_FALSE(items.empty());
  const auto& first = items.front();
  EXPECT_EQ(first.location.file, "bad.mon");
  EXPECT_EQ(first.location.line, m.line) << m.name << ": " << core::format(first);
  EXPECT_EQ(first.location.column, m.column) << m.name << ": " << core::format(first);
  const std::string all = first.message + " " + first.hint;
  EXPECT_NE(all.find(m.message), std::string::npos) << m.name << ": " << core::format(first);
}

INSTANTIATE_TEST_SUITE_P(Specs, MalformedSpec, ::testing::ValuesIn(kMalformed),
                         [](const auto& info) {
                           std::string n = info.param.name;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(SpecParser, ReportsEveryProblemInOneRun) {
  auto spec = parse_spec("INPUT a: bool;\nFTSPEC b;\n  c;\n  G a;\n", "many.mon");
  ASSERT_FALSE(spec.has_value());
  EXPECT_EQ(spec.error().details.error_count(), 3u) << spec.error().details.format_all();
}

// Arbitrary bytes never crash the parser and always give either a spec or located errors.
RC_GTEST_PROP(SpecParser, NeverCrashesOnArbitraryText, (const std::string& text)) {
  auto spec = parse_spec(text, "random.mon");
  if (!spec) {
    RC_ASSERT(!spec.error().details.items().empty());
    for (const auto& d : spec.error().details.items()) RC_ASSERT(d.location.line >= 1u);
  }
}

RC_GTEST_PROP(SpecParser, NeverCrashesOnMutatedValidSpecs, ()) {
  std::string text =
      "INPUT a, b: bool; x: float stale 2;\nDEFINE m := abs(x - 1);\nWATCHPOINTS w: m > 2;\n"
      "ACTIONPOINTS ap: w || a persist 3;\nFTSPEC f: G[0,3] (a U[1,2] b);\n"
      "PTSPEC h: H[2] a -> O[1,3] (m < 1);\nTESTS t.f: f while a latch;\n";
  const int edits = *rc::gen::inRange(1, 6);
  for (int i = 0; i < edits; ++i) {
    const auto pos =
        static_cast<std::size_t>(*rc::gen::inRange<int>(0, static_cast<int>(text.size())));
    const int kind = *rc::gen::inRange(0, 3);
    const char c = *rc::gen::elementOf(std::string("()[],;:=!&|-<>GFURHOST0123 a\n."));
    if (kind == 0 && pos < text.size()) text.erase(pos, 1);
    if (kind == 1) text.insert(pos, 1, c);
    if (kind == 2 && pos < text.size()) text[pos] = c;
  }
  auto spec = parse_spec(text, "mutant.mon");
  if (!spec) RC_ASSERT(!spec.error().details.items().empty());
}

}  // namespace
}  // namespace haven::monitor
