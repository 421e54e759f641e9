// The temporal engine against a naive reference written straight from the definitions: the
// whole trace in memory, every step and every moment recomputed.
//
// Reference semantics (docs/formats/verdicts.md):
//  * value: Kleene three-valued logic; a missing input is unknown; windows of past operators are
//    clipped at step 0 (empty: H, T true; O, S false); positions past the end are unknown.
//  * emission: an operator emits its verdict for step i at the first moment k ≥ i at which the
//    verdicts its operands have emitted by k determine it, whatever the operands' missing
//    verdicts turn out to be (at the end of the trace the missing ones are unknown), and not
//    before its verdict for step i - 1. Moment k < n is "after step k", moment n is "at the end".
#include "haven/monitor/monitor.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <tuple>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/monitor/parse.hpp"

namespace haven::monitor {
namespace {

using Row = std::vector<Sample>;

struct Emitted {
  std::int64_t step;
  Truth truth;
  std::int64_t moment;
  friend bool operator==(const Emitted&, const Emitted&) = default;
};

std::ostream& operator<<(std::ostream& os, const Emitted& e) {
  return os << "(step " << e.step << ", " << to_string(e.truth) << ", at " << e.moment << ")";
}

Spec parse_ok(const std::string& text) {
  auto spec = parse_spec(text, "test.mon");
  if (!spec) ADD_FAILURE() << spec.error().message << "\n" << spec.error().details.format_all();
  return spec ? *spec : Spec{};
}

// All rows [from, from + n) of a trace, one after the other, as Monitor::step_block takes them.
std::vector<Sample> rows_of(const std::vector<Row>& trace, std::size_t from, std::size_t n) {
  std::vector<Sample> rows;
  for (std::size_t i = from; i < from + n; ++i)
    rows.insert(rows.end(), trace[i].begin(), trace[i].end());
  return rows;
}

// Runs the engine; returns per formula the verdicts with the moment they came out: the step
// that decided them (FormulaVerdict::decided), which step() by step must be the step whose
// verdicts() reports them. With `blocks`, the trace goes through step_block() in blocks of these
// sizes (cycled, each at least 1), and the moments must come out the same.
std::vector<std::vector<Emitted>> run_engine(const Spec& spec, const std::vector<Row>& trace,
                                             const std::vector<std::size_t>& blocks = {}) {
  auto mon = Monitor::create(spec);
  EXPECT_TRUE(mon.has_value());
  std::vector<std::vector<Emitted>> out(spec.formulas.size());
  std::int64_t moment = 0;
  bool moments_ok = true;
  auto collect = [&] {
    for (const auto& v : mon->verdicts()) {
      out[v.formula].push_back({v.step, v.truth, v.decided});
      moments_ok = moments_ok && (!blocks.empty() || v.decided == moment);
    }
  };
  if (blocks.empty()) {
    for (const Row& row : trace) {
      mon->step(row);
      collect();
      ++moment;
    }
  } else {
    for (std::size_t at = 0, b = 0; at < trace.size(); ++b) {
      const std::size_t n = std::min(blocks[b % blocks.size()], trace.size() - at);
      mon->step_block(rows_of(trace, at, n), n);
      collect();
      at += n;
    }
    moment = static_cast<std::int64_t>(trace.size());
  }
  mon->finish();
  collect();
  EXPECT_TRUE(moments_ok) << "a verdict's decided step is not the step that reported it";
  return out;
}

// ---- the reference
class Reference {
 public:
  Reference(const std::vector<Row>& trace)
      : trace_(trace), n_(static_cast<std::int64_t>(trace.size())) {}

  struct Stream {
    std::vector<Truth> value;
    std::vector<std::int64_t> moment;
  };

  const Stream& eval(const ExprPtr& e) {
    auto it = memo_.find(e.get());
    if (it != memo_.end()) return it->second;
    Stream s;
    if (e->op == Op::signal || e->op == Op::boolean) {
      for (std::int64_t i = 0; i < n_; ++i) {
        s.value.push_back(e->op == Op::boolean ? truth_of(e->number != 0)
                                               : truth_of(trace_[i][e->index]));
        s.moment.push_back(i);
      }
    } else {
      std::vector<const Stream*> kids;
      for (const auto& a : e->args) kids.push_back(&eval(a));
      std::int64_t previous = 0;
      for (std::int64_t i = 0; i < n_; ++i) {
        for (std::int64_t k = std::max(i, previous); k <= n_; ++k) {
          auto v = determined(*e, kids, i, k);
          if (v) {
            s.value.push_back(*v);
            s.moment.push_back(k);
            previous = k;
            break;
          }
        }
        EXPECT_EQ(s.value.size(), static_cast<std::size_t>(i + 1)) << "never determined";
      }
    }
    return memo_.emplace(e.get(), std::move(s)).first->second;
  }

 private:
  // The operand's verdict at j as known at moment k; nullopt = not yet known.
  std::optional<Truth> known(const Stream& s, std::int64_t j, std::int64_t k) const {
    if (j >= n_) return k == n_ ? std::optional<Truth>(Truth::unknown) : std::nullopt;
    if (s.moment[j] <= k) return s.value[j];
    return std::nullopt;
  }

  static Truth all(std::int64_t from, std::int64_t to,
                   const std::function<Truth(std::int64_t)>& f) {
    Truth r = Truth::yes;
    for (std::int64_t j = from; j <= to; ++j) r = truth_and(r, f(j));
    return r;
  }
  static Truth any(std::int64_t from, std::int64_t to,
                   const std::function<Truth(std::int64_t)>& f) {
    Truth r = Truth::no;
    for (std::int64_t j = from; j <= to; ++j) r = truth_or(r, f(j));
    return r;
  }

  // The operator's definition over operand values given by `c(child, position)`.
  static Truth apply(const Expr& e, std::int64_t i,
                     const std::function<Truth(std::size_t, std::int64_t)>& c) {
    const std::int64_t a = e.lo, b = e.hi;
    switch (e.op) {
      case Op::not_op: return truth_not(c(0, i));
      case Op::and_op: return truth_and(c(0, i), c(1, i));
      case Op::or_op: return truth_or(c(0, i), c(1, i));
      case Op::implies: return truth_or(truth_not(c(0, i)), c(1, i));
      case Op::xor_op:
      case Op::iff: {
        Truth x = c(0, i), y = c(1, i);
        if (x == Truth::unknown || y == Truth::unknown) return Truth::unknown;
        return truth_of((x == y) == (e.op == Op::iff));
      }
      case Op::always: return all(i + a, i + b, [&](std::int64_t j) { return c(0, j); });
      case Op::eventually: return any(i + a, i + b, [&](std::int64_t j) { return c(0, j); });
      case Op::until:
        return any(i + a, i + b, [&](std::int64_t j) {
          return truth_and(c(1, j), all(i + a, j - 1, [&](std::int64_t m) { return c(0, m); }));
        });
      case Op::release:
        return all(i + a, i + b, [&](std::int64_t j) {
          return truth_or(c(1, j), any(i + a, j - 1, [&](std::int64_t m) { return c(0, m); }));
        });
      case Op::historically:
        return all(std::max<std::int64_t>(0, i - b), i - a,
                   [&](std::int64_t j) { return c(0, j); });
      case Op::once:
        return any(std::max<std::int64_t>(0, i - b), i - a,
                   [&](std::int64_t j) { return c(0, j); });
      case Op::since:
        return any(std::max<std::int64_t>(0, i - b), i - a, [&](std::int64_t j) {
          return truth_and(c(1, j), all(j + 1, i, [&](std::int64_t m) { return c(0, m); }));
        });
      case Op::trigger:
        return all(std::max<std::int64_t>(0, i - b), i - a, [&](std::int64_t j) {
          return truth_or(c(1, j), any(j + 1, i, [&](std::int64_t m) { return c(0, m); }));
        });
      default: ADD_FAILURE() << "operator " << op_name(e.op); return Truth::unknown;
    }
  }

  // Boolean connectives: try every completion of the missing operand values. Temporal
  // operators are monotone, so the completions all-false and all-true bound every other.
  std::optional<Truth> determined(const Expr& e, const std::vector<const Stream*>& kids,
                                  std::int64_t i, std::int64_t k) const {
    if (!is_temporal(e.op)) {
      std::optional<Truth> result;
      for (int mask = 0; mask < 4; ++mask) {
        Truth v = apply(e, i, [&](std::size_t child, std::int64_t j) {
          auto kv = known(*kids[child], j, k);
          return kv ? *kv : truth_of(((mask >> child) & 1) != 0);
        });
        if (result && *result != v) return std::nullopt;
        result = v;
      }
      return result;
    }
    auto with = [&](Truth fill) {
      return apply(e, i, [&](std::size_t child, std::int64_t j) {
        auto kv = known(*kids[child], j, k);
        return kv ? *kv : fill;
      });
    };
    Truth lo = with(Truth::no), hi = with(Truth::yes);
    if (lo != hi) return std::nullopt;
    return lo;
  }

  const std::vector<Row>& trace_;
  std::int64_t n_;
  std::map<const Expr*, Stream> memo_;
};

std::vector<Emitted> run_reference(const Formula& f, const std::vector<Row>& trace) {
  Reference ref(trace);
  const auto& s = ref.eval(f.expr);
  std::vector<Emitted> out;
  for (std::size_t i = 0; i < s.value.size(); ++i)
    out.push_back({static_cast<std::int64_t>(i), s.value[i], s.moment[i]});
  return out;
}

// ---- random formulas and traces
std::string gen_interval() {
  const int form = *rc::gen::inRange(0, 4);
  const int a = *rc::gen::inRange(0, 4);
  const int len = *rc::gen::inRange(0, 6);
  if (form == 0) return "[0,0]";
  if (form == 1) return fmt::format("[{}]", a + len);
  if (form == 2) return fmt::format("[{},{}]", a, a + len + 6);  // often longer than the trace
  return fmt::format("[{},{}]", a, a + len);
}

std::string gen_formula(int depth) {
  const int pick = *rc::gen::inRange(0, depth <= 0 ? 2 : 14);
  static const char* kLeaves[] = {"p", "q", "r", "true", "false"};
  switch (pick) {
    case 0:
    case 1: {
      int leaf = *rc::gen::weightedElement<int>({{6, 0}, {6, 1}, {6, 2}, {1, 3}, {1, 4}});
      return kLeaves[leaf];
    }
    case 2: return "!(" + gen_formula(depth - 1) + ")";
    case 3: return "G" + gen_interval() + " (" + gen_formula(depth - 1) + ")";
    case 4: return "F" + gen_interval() + " (" + gen_formula(depth - 1) + ")";
    case 5: return "H" + gen_interval() + " (" + gen_formula(depth - 1) + ")";
    case 6: return "O" + gen_interval() + " (" + gen_formula(depth - 1) + ")";
    default: {
      static const char* kBin[] = {"&&", "||", "->", "<->", "xor", "U", "R", "S", "T"};
      std::string op = kBin[*rc::gen::inRange(0, 9)];
      if (op.size() == 1) op += gen_interval();
      return "(" + gen_formula(depth - 1) + ") " + op + " (" + gen_formula(depth - 1) + ")";
    }
  }
}

std::vector<Row> gen_trace(int inputs) {
  const int n = *rc::gen::inRange(0, 18);
  std::vector<Row> trace;
  for (int i = 0; i < n; ++i) {
    Row row;
    for (int j = 0; j < inputs; ++j) {
      const int c = *rc::gen::weightedElement<int>({{5, 0}, {5, 1}, {1, 2}});
      row.push_back(c == 2 ? Sample{0, Status::stale} : Sample{static_cast<double>(c), Status::ok});
    }
    trace.push_back(row);
  }
  return trace;
}

// Block sizes for step_block: 1, sizes that do not divide the trace, and some longer than the
// engine's own block of 64 steps.
std::vector<std::size_t> gen_blocks() {
  const int count = *rc::gen::inRange(1, 4);
  std::vector<std::size_t> blocks;
  for (int i = 0; i < count; ++i) {
    const int kind = *rc::gen::inRange(0, 3);
    blocks.push_back(kind == 0   ? 1
                     : kind == 1 ? *rc::gen::inRange<std::size_t>(2, 20)
                                 : *rc::gen::inRange<std::size_t>(60, 300));
  }
  return blocks;
}

RC_GTEST_PROP(MonitorSemantics, MatchesTheNaiveReferenceOnRandomFormulasAndTraces, ()) {
  const std::string formula = gen_formula(*rc::gen::inRange(1, 4));
  const Spec spec = parse_ok("INPUT\n  p, q, r: bool;\nFTSPEC\n  f: " + formula + ";\n");
  RC_ASSERT(spec.formulas.size() == 1u);
  const auto trace = gen_trace(3);
  const auto blocks = gen_blocks();
  const auto engine = run_engine(spec, trace);
  const auto batch = run_engine(spec, trace, blocks);
  const auto reference = run_reference(spec.formulas[0], trace);
  if (engine[0] != reference || batch[0] != reference) {
    std::string rows;
    for (const auto& row : trace) {
      for (const auto& c : row) rows += c.status != Status::ok ? "-" : (c.value != 0 ? "1" : "0");
      rows += " ";
    }
    RC_FAIL(fmt::format("formula {}\ntrace (pqr per step) {}\nstep path {}, batch path {}", formula,
                        rows, engine[0] == reference ? "ok" : "differs",
                        batch[0] == reference ? "ok" : "differs"));
  }
}

// Shapes for the engine's fast paths (monitor.cpp): formulas whose windows are short next to the
// trace, so that every verdict ring wraps around many times (the rings are sized from the
// readers' look-back, not from the trace); and past-time formulas, whose nodes all take the
// synchronous O(1) kernels (last-time counters), with negations folded into the reads.
std::string gen_short_interval() {
  const int a = *rc::gen::inRange(0, 3);
  const int len = *rc::gen::inRange(0, 4);
  return *rc::gen::inRange(0, 3) == 0 ? fmt::format("[{}]", a + len)
                                      : fmt::format("[{},{}]", a, a + len);
}

std::string gen_fast_path_formula(int depth, bool past_only) {
  const int pick = *rc::gen::inRange(0, depth <= 0 ? 2 : 12);
  static const char* kLeaves[] = {"p", "q", "r", "true", "false"};
  static const char* kUnary[] = {"!", "H", "O", "G", "F"};
  static const char* kBinary[] = {"&&", "||", "->", "<->", "xor", "S", "T", "U", "R"};
  if (pick < 2) {
    const int leaf = *rc::gen::weightedElement<int>({{6, 0}, {6, 1}, {6, 2}, {1, 3}, {1, 4}});
    return kLeaves[leaf];
  }
  if (pick < 6) {
    std::string op = kUnary[*rc::gen::inRange(0, past_only ? 3 : 5)];
    if (op != "!") op += gen_short_interval();
    return op + " (" + gen_fast_path_formula(depth - 1, past_only) + ")";
  }
  std::string op = kBinary[*rc::gen::inRange(0, past_only ? 7 : 9)];
  if (op.size() == 1) op += gen_short_interval();
  return "(" + gen_fast_path_formula(depth - 1, past_only) + ") " + op + " (" +
         gen_fast_path_formula(*rc::gen::inRange(0, depth), past_only) + ")";
}

std::vector<Row> gen_long_trace(int inputs) {
  // longer than the rings, which hold a block of 64 steps more than their readers look back
  const int n = *rc::gen::inRange(130, 300);
  // runs of equal values, as in a recorded trace, with now and then a missing sample
  const int flip_one_in = *rc::gen::inRange(1, 4);
  std::vector<Row> trace;
  Row row(static_cast<std::size_t>(inputs), Sample{0, Status::ok});
  for (int i = 0; i < n; ++i) {
    for (auto& c : row) {
      if (*rc::gen::inRange(0, flip_one_in) != 0) continue;
      const int v = *rc::gen::weightedElement<int>({{5, 0}, {5, 1}, {1, 2}});
      c = v == 2 ? Sample{0, Status::stale} : Sample{static_cast<double>(v), Status::ok};
    }
    trace.push_back(row);
  }
  return trace;
}

// step() by step, and step_block() over `blocks`.
void check_against_reference(const std::string& formula, const std::vector<Row>& trace,
                             const std::vector<std::size_t>& blocks) {
  const Spec spec = parse_ok("INPUT\n  p, q, r: bool;\nFTSPEC\n  f: " + formula + ";\n");
  RC_ASSERT(spec.formulas.size() == 1u);
  const auto engine = run_engine(spec, trace);
  const auto batch = run_engine(spec, trace, blocks);
  const auto reference = run_reference(spec.formulas[0], trace);
  if (engine[0] != reference || batch[0] != reference) {
    std::string rows;
    for (const auto& row : trace) {
      for (const auto& c : row) rows += c.status != Status::ok ? "-" : (c.value != 0 ? "1" : "0");
      rows += " ";
    }
    RC_FAIL(fmt::format("formula {}\ntrace (pqr per step) {}\nstep path {}, batch path {}", formula,
                        rows, engine[0] == reference ? "ok" : "differs",
                        batch[0] == reference ? "ok" : "differs"));
  }
}

// Each case tries a formula on several traces: a ring too short shows only when an old verdict
// is read after it was overwritten, which one trace may not provoke.
RC_GTEST_PROP(MonitorSemantics, MatchesTheReferenceOnTracesLongerThanEveryRing, ()) {
  const std::string formula = gen_fast_path_formula(*rc::gen::inRange(1, 5), false);
  for (int t = 0; t < 3; ++t) check_against_reference(formula, gen_long_trace(3), gen_blocks());
}

RC_GTEST_PROP(MonitorSemantics, PastTimeFormulasMatchTheReferenceOnLongTraces, ()) {
  const std::string formula = gen_fast_path_formula(*rc::gen::inRange(1, 6), true);
  for (int t = 0; t < 2; ++t) check_against_reference(formula, gen_long_trace(3), gen_blocks());
}

// Every operator alone, including [0,0] and windows past the end of a short trace.
TEST(MonitorSemantics, EveryOperatorAloneMatchesTheReferenceExhaustivelyOnShortTraces) {
  const char* formulas[] = {"G[0,0] p",   "G[1,3] p",   "G[2] p",     "F[0,0] p",   "F[1,3] p",
                            "F[0,9] p",   "H[0,0] p",   "H[1,3] p",   "H[2] p",     "O[0,0] p",
                            "O[2,4] p",   "O[0,9] p",   "p U[0,0] q", "p U[1,3] q", "p U[0,9] q",
                            "p R[0,0] q", "p R[1,3] q", "p R[2,9] q", "p S[0,0] q", "p S[1,3] q",
                            "p S[0,9] q", "p T[0,0] q", "p T[1,3] q", "p T[2,9] q", "p && q",
                            "p || q",     "p -> q",     "p <-> q",    "p xor q",    "!p"};
  // every trace of length 4 over {false, true, missing} for p and q
  for (const char* f : formulas) {
    const Spec spec = parse_ok(fmt::format("INPUT p, q: bool;\nFTSPEC {};\n", f));
    for (int code = 0; code < 6561; code += 7) {  // a spread of the 9^4 traces
      std::vector<Row> trace;
      int c = code;
      for (int i = 0; i < 4; ++i) {
        Row row;
        for (int j = 0; j < 2; ++j) {
          const int v = c % 3;
          c /= 3;
          row.push_back(v == 2 ? Sample{0, Status::stale}
                               : Sample{static_cast<double>(v), Status::ok});
        }
        trace.push_back(row);
      }
      const auto engine = run_engine(spec, trace);
      const auto reference = run_reference(spec.formulas[0], trace);
      ASSERT_EQ(engine[0], reference) << f << " trace code " << code;
    }
  }
}

// Every windowed operator alone on traces longer than twice its rings (a ring holds its readers'
// look-back and the engine's block of 64 steps), so that each verdict ring wraps: a ring sized
// one verdict short reads an overwritten verdict here. Step by step and in blocks.
// Each formula over the boolean inputs p, q alone, on the traces make(0), ..., make(traces - 1),
// step by step and in `blocks`, against the reference.
template <class MakeTrace>
void expect_each_matches_the_reference(std::span<const char* const> formulas, int traces,
                                       MakeTrace&& make, const std::vector<std::size_t>& blocks) {
  for (const char* f : formulas) {
    const Spec spec = parse_ok(fmt::format("INPUT p, q: bool;\nFTSPEC {};\n", f));
    for (int t = 0; t < traces; ++t) {
      const std::vector<Row> trace = make(t);
      const auto reference = run_reference(spec.formulas[0], trace);
      ASSERT_EQ(run_engine(spec, trace)[0], reference) << f << " trace " << t;
      ASSERT_EQ(run_engine(spec, trace, blocks)[0], reference) << f << " trace " << t;
    }
  }
}

TEST(MonitorSemantics, EveryOperatorAloneMatchesTheReferenceWhenItsRingsWrap) {
  const char* formulas[] = {"G[1,3] p",
                            "F[0,2] p",
                            "H[2,4] p",
                            "O[1,3] p",
                            "p U[0,3] q",
                            "p U[2,4] q",
                            "p R[1,3] q",
                            "p S[0,3] q",
                            "p S[2,4] q",
                            "p T[1,3] q",
                            "F[0,2] (p U[1,2] q)",
                            "G[0,2] p && F[1,3] q"};
  std::uint32_t state = 12345u;  // a fixed LCG: the same traces every run
  auto next = [&] { return (state = state * 1103515245u + 12345u) >> 16; };
  expect_each_matches_the_reference(
      formulas, 40,
      [&](int) {
        std::vector<Row> trace;
        for (int i = 0; i < 300; ++i) {
          Row row;
          for (int j = 0; j < 2; ++j) {
            const std::uint32_t v = next() % 7;  // mostly known, now and then missing
            row.push_back(v == 6 ? Sample{0, Status::stale}
                                 : Sample{static_cast<double>(v & 1u), Status::ok});
          }
          trace.push_back(row);
        }
        return trace;
      },
      {7, 1, 64, 100, 13});
}

// Traces over p, q from a fixed LCG (the same traces every run), mostly known and slowly
// changing: each input keeps its last value with `keep` chances in keep + 3, else takes a fresh
// 0 or 1 (2 chances) or is stale (1).
class SlowTraces {
 public:
  explicit SlowTraces(std::uint32_t seed) : state_(seed) {}
  std::uint32_t next() { return (state_ = state_ * 1103515245u + 12345u) >> 16; }
  std::vector<Row> make(int length, std::uint32_t keep) {
    std::vector<Row> trace;
    for (int i = 0; i < length; ++i) {
      Row row;
      for (int j = 0; j < 2; ++j) {
        const std::uint32_t v = next() % (keep + 3);
        const Sample fresh{static_cast<double>(v & 1u), Status::ok};
        row.push_back(v == keep + 2 ? Sample{0, Status::stale}
                                    : (i > 0 && v < keep ? trace.back()[j] : fresh));
      }
      trace.push_back(row);
    }
    return trace;
  }

 private:
  std::uint32_t state_;
};

// The connectives over lagging operands (advance_lagging): operands that catch up in bursts (G's
// false verdicts, F's true ones), [0,0] windows, a window longer than the trace (nothing known
// before finish()), unknown inputs, and traces that end mid-window; step by step and in blocks
// that end mid-burst.
TEST(MonitorSemantics, LaggingConnectivesMatchTheReferenceWhenTheirOperandsCatchUp) {
  const char* formulas[] = {"G[0,3] p && F[1,5] q",  "G[0,0] p && F[0,0] q",
                            "G[2,6] p xor F[0,3] q", "(p U[0,4] q) || G[1,2] p",
                            "F[1,3] p -> G[0,2] q",  "G[0,400] p && q",
                            "q xor F[0,500] p",      "(G[0,2] p && F[0,4] q) <-> H[0,3] q"};
  SlowTraces traces(2026u);
  expect_each_matches_the_reference(
      formulas, 24,
      [&](int t) {
        return traces.make(t < 4 ? t * 3 : 40 + static_cast<int>(traces.next() % 260), 6);
      },
      {64, 3, 100, 1, 29});
}

// Each formula on `traces` slowly changing traces (SlowTraces(seed)) of 0, 40, 80, ... steps for
// the first `short_ones`, then of 64 to 64 + spread - 1, with runs of about 6 and 60 equal
// samples in turn (a window of 64 steps then often holds no event or one): in blocks of 64
// (aligned to the words, and off by 3 after the first short block), of 1, 29 and 100, against
// the reference, step by step as well (or in the given blocks); then again (seed + 7) in blocks
// of several words — a whole engine block of 256 steps (4 words), 130 and 200 (the last word
// short), with 3 and 1 between —, in which the kernels go a word at a time.
void expect_each_matches_the_reference_a_word_at_a_time(std::span<const char* const> formulas,
                                                        std::uint32_t seed, int traces,
                                                        int short_ones, std::uint32_t spread,
                                                        const std::vector<std::size_t>& blocks = {
                                                            64, 64, 3, 64, 64, 1, 29, 100}) {
  for (const bool words : {false, true}) {
    SlowTraces slow(words ? seed + 7 : seed);
    expect_each_matches_the_reference(
        formulas, traces,
        [&](int t) {
          return slow.make(t < short_ones ? t * 40 : 64 + static_cast<int>(slow.next() % spread),
                           t % 2 == 0 ? 6 : 60);
        },
        words ? std::vector<std::size_t>{256, 3, 130, 1, 200} : blocks);
  }
}

// The lagging kernels' tests: the slowly changing traces in the word-at-a-time tests' blocks
// (seed), then again (seed + 1) in uneven blocks of 1 to 100 steps, so that the step kernel goes
// on from whatever state a block leaves.
void expect_lagging_kernels_match_the_reference(std::span<const char* const> formulas,
                                                std::uint32_t seed) {
  expect_each_matches_the_reference_a_word_at_a_time(formulas, seed, 6, 2, 336);
  expect_each_matches_the_reference_a_word_at_a_time(formulas, seed + 1, 6, 2, 336,
                                                     {64, 1, 40, 1, 1, 64, 2, 1, 100, 1});
}

// The synchronous nodes' word-parallel kernels (a block's verdicts as two 64-bit masks): AND /
// XOR over atoms, read as is and negated, H / O and S / T with windows around a word's width
// (w = hi - lo of 0, 1, 62, 63, 64, 65, 197), lo below, at and above it (p's positions in q's
// frame, the carries of the last positions), alone and nested, on traces of 0-499 steps.
TEST(MonitorSemantics, SynchronousNodesMatchTheReferenceAWordAtATime) {
  const char* formulas[] = {"p && q",
                            "!p || q",
                            "p xor !q",
                            "p <-> q",
                            "H[0,0] p",
                            "O[0,1] p",
                            "H[1,2] !p",
                            "H[0,62] p",
                            "O[0,63] p",
                            "H[0,64] p",
                            "H[3,68] q",
                            "O[64,64] p",
                            "H[65,262] p",
                            "O[2,130] (p && q)",
                            "H[0,5] (p xor q)",
                            "(p -> q) && H[1,70] q",
                            "H[0,3] (O[0,2] p && H[1,4] !q)",
                            "(p && q) xor O[64,65] !p",
                            "p S[0,0] q",
                            "p S[0,3] q",
                            "p T[1,2] q",
                            "p S[0,63] q",
                            "p S[2,64] q",
                            "p T[63,64] q",
                            "p S[64,140] q",
                            "p S[70,75] q",
                            "!p S[1,65] (q && p)",
                            "H[0,2] p S[5,66] O[0,3] q"};
  expect_each_matches_the_reference_a_word_at_a_time(formulas, 1221u, 12, 3, 436);
}

// G / F and U / R over synchronous operands, a block at a time (always_sync_block,
// until_sync_block): bursts of false (G) or decided (U) verdicts, closing steps unknown or true by
// the unknowns in their windows (w around 64), U's fallback to its cursor kernel while an unknown
// is in reach, on such traces of 0-399 steps (fewer: the reference takes a window's time per
// step and moment).
TEST(MonitorSemantics, FutureOperatorsOverSynchronousOperandsMatchTheReferenceAWordAtATime) {
  const char* formulas[] = {"G[0,0] p",
                            "F[0,3] p",
                            "G[0,63] p",
                            "F[2,64] (p && q)",
                            "G[64,65] !p",
                            "F[66,140] p",
                            "G[1,70] H[0,2] p",
                            "G[0,5] (p S[0,3] q) || F[0,1] q",
                            "p U[0,0] q",
                            "p U[0,3] q",
                            "p R[2,64] q",
                            "p U[63,65] q",
                            "!p U[1,70] (q && p)",
                            "p U[0,5] H[0,2] q"};
  expect_each_matches_the_reference_a_word_at_a_time(formulas, 1222u, 6, 2, 336);
}

// AND / XOR over lagging operands a block at a time (lagging_block): the faster operand (either
// one, an atom, a shorter window, a synchronous H) deciding alone over runs of 1 to 60 positions
// and more than 8 (its 8-position scan, and the long-run path from `done`), read as is and negated
// (|| and ->), up to its count (the ring holds older verdicts beyond: rings wrap), the leader
// changing between the operands, a lagging AND as an operand, XOR decided
// by unknowns (stale samples), windows beyond a block; on such traces of 0-399 steps.
TEST(MonitorSemantics, LaggingConnectivesMatchTheReferenceAWordAtATime) {
  const char* formulas[] = {"q && G[0,1] p",
                            "F[0,1] p xor q",
                            "G[0,3] p && q",
                            "q || F[0,2] p",
                            "G[0,100] p && q",
                            "q || G[0,130] p",
                            "F[0,90] p -> q",
                            "F[0,90] p && G[0,5] q",
                            "G[0,9] p || F[3,70] !q",
                            "G[0,64] p xor q",
                            "F[2,66] p <-> !q",
                            "(p U[0,80] q) && F[0,3] q",
                            "H[0,2] p -> G[10,200] q",
                            "(G[0,70] p && q) && F[0,65] !q",
                            "(G[0,70] p xor q) || F[0,30] (p && G[0,3] q)"};
  expect_each_matches_the_reference_a_word_at_a_time(formulas, 1223u, 6, 2, 336);
}

// H / O over children that may lag, a block at a time (historically_block): a G / F / U child
// emitting one verdict a step or in bursts, windows around a word's width (w = hi - lo of 0, 1,
// 63, 64, 65, 130), lo up to 70 (the child's count then below the pending step's window end, the
// steps decided early by a false), read as is and negated, nested, on traces of 0-399 steps;
// also with blocks of one (the step kernel) between the blocks, which go on from the state a
// block leaves.
TEST(MonitorSemantics, LaggingPastOperatorsMatchTheReferenceAWordAtATime) {
  const char* formulas[] = {
      "H[0,0] F[0,1] p",        "H[0,3] G[0,5] p",          "O[1,2] G[0,9] !p",
      "H[0,63] F[0,2] q",       "O[2,66] G[0,70] p",        "H[64,65] F[0,40] p",
      "H[5,135] G[0,100] q",    "O[70,70] G[3,64] p",       "H[0,10] (p U[0,20] q)",
      "H[0,4] (G[0,3] p && q)", "O[0,2] H[1,65] F[0,30] !q"};
  expect_lagging_kernels_match_the_reference(formulas, 1224u);
}

// U / R over operands that may lag (advance_until, its early returns): p lagging behind q by up
// to 64 steps (the pending step then decided by q alone: true at a q-true at its window's start,
// false once q is known false over the whole window), q lagging, both, windows of 0 to 69 steps,
// read as is and negated, on traces with unknown inputs.
TEST(MonitorSemantics, LaggingUntilMatchesTheReferenceAWordAtATime) {
  const char* formulas[] = {"F[0,30] p U[0,5] q",          "G[0,40] p U[2,10] q",
                            "F[0,64] p U[0,0] q",          "F[0,6] !p R[0,3] !q",
                            "p U[0,8] F[0,20] q",          "G[0,3] p R[1,70] F[0,2] q",
                            "F[0,10] p U[0,65] G[0,30] q", "H[0,2] F[0,9] p U[0,12] q"};
  expect_lagging_kernels_match_the_reference(formulas, 1226u);
}

// AND / XOR with one synchronous operand (lagging_block's path where that one always leads): an
// atom, a synchronous AND, H or O, decisive over runs longer than a block ahead of an operand
// lagging by up to 300 steps, read as is and negated (|| and ->), XOR decided by the
// synchronous operand's unknowns, a lagging U or AND as the other operand, either order.
TEST(MonitorSemantics, LaggingConnectivesOverASynchronousOperandMatchTheReferenceAWordAtATime) {
  const char* formulas[] = {"(p && q) && G[0,300] p",    "G[0,70] p || H[0,5] q",
                            "O[0,80] q -> F[0,65] p",    "F[0,130] p xor (p && !q)",
                            "H[2,3] p && (q U[0,70] p)", "q && (G[0,9] p && F[0,40] q)",
                            "(!p || q) <-> G[1,66] q"};
  expect_lagging_kernels_match_the_reference(formulas, 1228u);
}

// S / T over operands that may lag (advance_since, its block over synchronous or lagging
// children): p lagging behind a synchronous q (the pending step decided false by q and the last
// p-false alone, or waiting for p), q lagging behind a synchronous p, both lagging, lo of 0 (the
// witness at the step itself) and beyond a block, windows wider than a block, read negated (T),
// on traces with unknown inputs (a p-unknown is not true: s1).
TEST(MonitorSemantics, LaggingSinceMatchesTheReferenceAWordAtATime) {
  const char* formulas[] = {"G[0,30] p S[0,5] q",
                            "F[0,20] p S[3,70] q",
                            "p S[0,8] G[0,40] q",
                            "F[0,6] !p T[1,65] q",
                            "G[0,10] p S[0,12] F[0,25] q",
                            "(G[0,3] p && q) T[0,3] O[0,70] q",
                            "H[0,2] F[0,9] p S[2,40] (q && p)"};
  expect_lagging_kernels_match_the_reference(formulas, 1230u);
}

// A subformula written more than once, in one formula or in several, is one node (the same
// operator over the same operands read the same way, with the same interval; AND / XOR in
// either order); subformulas that differ in any of these are not. Every formula of the spec
// against the reference, step by step and in blocks, each formula over the same trace.
TEST(MonitorSemantics, RepeatedSubformulasAreSharedAndNearMissesAreNot) {
  const char* formulas[] = {"G[0,3] p && q",
                            "q && G[0,3] p",
                            "G[0,4] p && q",
                            "G[1,3] p && q",
                            "F[0,3] p && q",
                            "G[0,3] !p && q",
                            "G[0,3] p || q",
                            "(p U[0,3] q) && (q U[0,3] p)",
                            "(q U[0,3] p) xor (p U[0,3] q)",
                            "p S[1,2] q",
                            "q S[1,2] p",
                            "p xor q",
                            "q <-> p",
                            "H[0,2] (p && q) || O[0,2] (q && p)",
                            "H[0,2] (p && !q) && O[0,2] (!p && q)"};
  std::string text = "INPUT p, q: bool;\nFTSPEC\n";
  for (const char* f : formulas) text += fmt::format("  {};\n", f);
  const Spec spec = parse_ok(text);
  ASSERT_EQ(spec.formulas.size(), std::size(formulas));
  SlowTraces slow(1240u);
  for (int t = 0; t < 8; ++t) {
    const std::vector<Row> trace =
        slow.make(t == 0 ? 0 : 20 + static_cast<int>(slow.next() % 300), t % 2 == 0 ? 6 : 60);
    const auto engine = run_engine(spec, trace);
    const auto batch = run_engine(spec, trace, {256, 3, 64, 1, 100});
    for (std::size_t f = 0; f < spec.formulas.size(); ++f) {
      const auto reference = run_reference(spec.formulas[f], trace);
      ASSERT_EQ(engine[f], reference) << formulas[f] << " trace " << t;
      ASSERT_EQ(batch[f], reference) << formulas[f] << " trace " << t << " (blocks)";
    }
  }
}

TEST(MonitorSemantics, FutureVerdictsComeAsSoonAsDecided) {
  const Spec spec = parse_ok("INPUT p: bool;\nFTSPEC g: G[0,5] p; f: F[0,5] p;\n");
  std::vector<Row> trace(8, Row{{1, Status::ok}});
  trace[2] = Row{{0, Status::ok}};
  const auto out = run_engine(spec, trace);
  // G: the violation at step 2 decides steps 0..2 false at once, at moment 2.
  ASSERT_GE(out[0].size(), 3u);
  EXPECT_EQ(out[0][0], (Emitted{0, Truth::no, 2}));
  EXPECT_EQ(out[0][2], (Emitted{2, Truth::no, 2}));
  // F: the witness at step 0 decides step 0 at once.
  EXPECT_EQ(out[1][0], (Emitted{0, Truth::yes, 0}));
  // G for step 3 needs steps 3..8: the trace ends at 7, so it is unknown at the end.
  EXPECT_EQ(out[0][3], (Emitted{3, Truth::unknown, 8}));
}

TEST(MonitorSemantics, EmptyTraceGivesNoVerdicts) {
  const Spec spec = parse_ok("INPUT p: bool;\nFTSPEC G[0,3] p;\n");
  const auto out = run_engine(spec, {});
  EXPECT_TRUE(out[0].empty());
}

// The paper's heading property (Section 2.4): in auto mode, the heading was achieved within the
// last 2 s or changed within the last 3 s.
class HeadingProperty : public ::testing::Test {
 protected:
  Spec spec_ = parse_ok(
      "INPUT\n  mode_auto, hdg_achieved, hdg_changed: bool;\n"
      "PTSPEC\n  hdg_ok: mode_auto -> (O[2] hdg_achieved || O[3] hdg_changed);\n");
  // Steps 0..n-1 in auto mode; events at the given steps.
  std::vector<Truth> run(int n, std::vector<int> achieved, std::vector<int> changed) {
    std::vector<Row> trace;
    for (int i = 0; i < n; ++i) {
      const bool a = std::find(achieved.begin(), achieved.end(), i) != achieved.end();
      const bool c = std::find(changed.begin(), changed.end(), i) != changed.end();
      trace.push_back({{1, Status::ok}, {a ? 1.0 : 0.0, Status::ok}, {c ? 1.0 : 0.0, Status::ok}});
    }
    std::vector<Truth> out;
    const auto emitted = run_engine(spec_, trace);
    for (const auto& e : emitted[0]) {
      EXPECT_EQ(e.moment, e.step) << "a past-time verdict comes out at its own step";
      out.push_back(e.truth);
    }
    return out;
  }
};

TEST_F(HeadingProperty, AchievedTwoStepsAgoStillHolds) {
  auto v = run(6, {1}, {});
  EXPECT_EQ(v[3], Truth::yes);  // 3 - 1 = 2 s: just inside
  EXPECT_EQ(v[4], Truth::no);   // 3 s: just outside
}

TEST_F(HeadingProperty, ChangedThreeStepsAgoStillHolds) {
  auto v = run(7, {}, {1});
  EXPECT_EQ(v[4], Truth::yes);  // 3 s: just inside
  EXPECT_EQ(v[5], Truth::no);   // 4 s: just outside
}

TEST_F(HeadingProperty, FailsAtTheStartWithoutEvents) {
  auto v = run(2, {}, {});
  EXPECT_EQ(v[0], Truth::no);
  EXPECT_EQ(v[1], Truth::no);
}

TEST_F(HeadingProperty, HoldsOutsideAutoModeAndIsUnknownWhenTheModeIsMissing) {
  std::vector<Row> trace = {{{0, Status::ok}, {0, Status::ok}, {0, Status::ok}},
                            {{0, Status::stale}, {0, Status::ok}, {0, Status::ok}},
                            {{0, Status::stale}, {1, Status::ok}, {0, Status::ok}}};
  const auto all = run_engine(spec_, trace);
  const auto& out = all[0];
  EXPECT_EQ(out[0].truth, Truth::yes);
  EXPECT_EQ(out[1].truth, Truth::unknown);
  EXPECT_EQ(out[2].truth, Truth::yes);  // achieved now: true whatever the mode
}

// ---- limit checks
class LimitChecks : public ::testing::Test {
 protected:
  static Monitor make(const std::string& text) {
    auto spec = parse_spec(text, "lc.mon");
    EXPECT_TRUE(spec.has_value()) << (spec ? "" : spec.error().details.format_all());
    auto m = Monitor::create(*spec);
    EXPECT_TRUE(m.has_value());
    return std::move(*m);
  }
};

TEST_F(LimitChecks, WatchpointStartsStaleAndAgesToStale) {
  Monitor m = make("INPUT x: float stale 2;\nWATCHPOINTS hot: x > 10;\n");
  m.step(Row{{0, Status::stale}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::stale);  // nothing has arrived yet
  m.step(Row{{12, Status::ok}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::true_state);
  m.step(Row{{0, Status::stale}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::true_state);  // 1 step old: held
  m.step(Row{{0, Status::stale}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::true_state);  // 2 steps old: still held
  m.step(Row{{0, Status::stale}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::stale);  // 3 steps old: beyond the limit
  m.step(Row{{3, Status::ok}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::false_state);
}

TEST_F(LimitChecks, NanIsErrorAndDivisionByZeroToo) {
  Monitor m = make("INPUT x, y: float;\nWATCHPOINTS hot: x > 10; ratio: x / y > 1;\n");
  m.step(Row{{0, Status::error}, {1, Status::ok}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::error);
  m.step(Row{{5, Status::ok}, {0, Status::ok}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::false_state);
  EXPECT_EQ(m.watchpoint_state(1), LcState::error);
  // a NaN does not leave the old value held for the staleness limit
  m.step(Row{{0, Status::stale}, {1, Status::ok}});
  EXPECT_EQ(m.watchpoint_state(0), LcState::stale);
}

TEST_F(LimitChecks, AndGivesFalseOverErrorOverStaleAndOrMirrorsIt) {
  Monitor m = make(
      "INPUT a, b: float;\nWATCHPOINTS wa: a > 0; wb: b > 0;\n"
      "ACTIONPOINTS both: wa && wb; either: wa || wb;\n");
  struct Case {
    Sample a, b;
    LcState and_state, or_state;
  };
  const Sample t{1, Status::ok}, f{-1, Status::ok}, e{0, Status::error}, s{0, Status::stale};
  const Case cases[] = {
      {f, e, LcState::false_state, LcState::error},
      {e, f, LcState::false_state, LcState::error},
      {f, s, LcState::false_state, LcState::stale},
      {e, s, LcState::error, LcState::error},
      {s, e, LcState::error, LcState::error},
      {s, s, LcState::stale, LcState::stale},
      {t, e, LcState::error, LcState::true_state},
      {t, s, LcState::stale, LcState::true_state},
      {t, t, LcState::true_state, LcState::true_state},
      {f, f, LcState::false_state, LcState::false_state},
  };
  for (const Case& c : cases) {
    m.step(Row{c.a, c.b});
    EXPECT_EQ(m.actionpoint_state(0), c.and_state)
        << to_string(lc_state(c.a)) << " " << to_string(lc_state(c.b));
    EXPECT_EQ(m.actionpoint_state(1), c.or_state)
        << to_string(lc_state(c.a)) << " " << to_string(lc_state(c.b));
  }
}

TEST_F(LimitChecks, PersistenceNeedsNTrueSamplesInARow) {
  Monitor m =
      make("INPUT x: float;\nWATCHPOINTS hot: x > 10;\nACTIONPOINTS alarm: hot persist 3;\n");
  const double xs[] = {20, 20, 20, 5, 20, 20, 20, 20};
  const LcState want[] = {LcState::stale,       LcState::stale,       LcState::true_state,
                          LcState::false_state, LcState::false_state, LcState::false_state,
                          LcState::true_state,  LcState::true_state};
  for (int i = 0; i < 8; ++i) {
    m.step(Row{{xs[i], Status::ok}});
    EXPECT_EQ(m.actionpoint_state(0), want[i]) << "step " << i;
  }
  m.step(Row{{0, Status::error}});
  EXPECT_EQ(m.actionpoint_state(0), LcState::error);
}

TEST_F(LimitChecks, ActionpointTrueFailsTheTestAndLatchingKeepsIt) {
  Monitor m = make(
      "INPUT x: float;\nWATCHPOINTS hot: x > 10;\nACTIONPOINTS alarm: hot;\n"
      "TESTS\n  t.plain: alarm;\n  t.latched: alarm latch;\n");
  const double xs[] = {0, 20, 0};
  std::vector<TestRecord> recs;
  m.step(Row{{0, Status::stale}});
  for (auto& r : m.test_records()) recs.push_back(r);
  for (double x : xs) {
    m.step(Row{{x, Status::ok}});
    for (auto& r : m.test_records()) recs.push_back(r);
  }
  ASSERT_EQ(recs.size(), 4u);
  EXPECT_EQ(recs[0].results, (std::vector<TestResult>{TestResult::unknown, TestResult::unknown}));
  EXPECT_EQ(recs[1].results, (std::vector<TestResult>{TestResult::pass, TestResult::pass}));
  EXPECT_EQ(recs[2].results, (std::vector<TestResult>{TestResult::fail, TestResult::fail}));
  EXPECT_EQ(recs[3].results, (std::vector<TestResult>{TestResult::pass, TestResult::fail}));
}

TEST(MonitorTests, FormulaTestsWaitForTheVerdictAndHonourTheirEnable) {
  auto spec = parse_spec(
      "INPUT x: float; en: bool;\nFTSPEC\n  rises: F[0,2] (x > 3);\n"
      "TESTS\n  t.rises: rises while en;\n",
      "t.mon");
  ASSERT_TRUE(spec.has_value()) << spec.error().details.format_all();
  auto m = Monitor::create(*spec);
  ASSERT_TRUE(m.has_value());
  const double xs[] = {0, 0, 0, 0, 5};
  const bool en[] = {true, false, true, true, true};
  std::vector<TestRecord> recs;
  for (int i = 0; i < 5; ++i) {
    m->step(Row{{xs[i], Status::ok}, {en[i] ? 1.0 : 0.0, Status::ok}});
    for (auto& r : m->test_records()) recs.push_back(r);
  }
  m->finish();
  for (auto& r : m->test_records()) recs.push_back(r);
  ASSERT_EQ(recs.size(), 5u);
  EXPECT_EQ(recs[0].results[0], TestResult::fail);     // window 0..2 closed without x > 3
  EXPECT_EQ(recs[1].results[0], TestResult::unknown);  // not enabled
  EXPECT_EQ(recs[2].results[0], TestResult::pass);     // witness at step 4
  EXPECT_EQ(recs[4].results[0], TestResult::pass);
}

// ---- the batch path (step_block) against the step path

// Everything a run reports: the verdicts and the test records with the steps that decided them,
// and the limit-check states after the last step of each call.
struct Reported {
  std::vector<std::tuple<std::uint32_t, std::int64_t, Truth, std::int64_t>> verdicts;
  std::vector<std::tuple<std::int64_t, std::int64_t, std::vector<TestResult>>> records;
  std::map<std::int64_t, std::vector<LcState>> lc;  // steps() → watchpoints, then actionpoints
  friend bool operator==(const Reported&, const Reported&) = default;
};

// blocks empty: step() by step; else step_block() over blocks of these sizes (cycled).
Reported run_reporting(const Spec& spec, const std::vector<Row>& trace,
                       const std::vector<std::size_t>& blocks) {
  auto mon = Monitor::create(spec);
  EXPECT_TRUE(mon.has_value());
  Reported out;
  auto collect = [&](bool lc) {
    for (const auto& v : mon->verdicts())
      out.verdicts.emplace_back(v.formula, v.step, v.truth, v.decided);
    for (const auto& r : mon->test_records())
      out.records.emplace_back(r.step, r.decided, r.results);
    if (!lc) return;
    std::vector<LcState>& states = out.lc[mon->steps()];
    for (std::size_t i = 0; i < spec.watchpoints.size(); ++i)
      states.push_back(mon->watchpoint_state(i));
    for (std::size_t i = 0; i < spec.actionpoints.size(); ++i)
      states.push_back(mon->actionpoint_state(i));
  };
  for (std::size_t at = 0, b = 0; at < trace.size(); ++b) {
    const std::size_t n =
        blocks.empty() ? 1 : std::min(blocks[b % blocks.size()], trace.size() - at);
    if (blocks.empty()) {
      mon->step(trace[at]);
    } else {
      mon->step_block(rows_of(trace, at, n), n);
    }
    collect(true);
    at += n;
  }
  mon->finish();
  collect(false);
  return out;
}

// p, q, r: bool, x: float; missing (stale) and NaN (error) samples now and then.
std::vector<Row> gen_trace_with_errors() {
  const int n = *rc::gen::inRange(0, 300);
  std::vector<Row> trace;
  Row row(4, Sample{0, Status::ok});
  for (int i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < row.size(); ++j) {
      if (*rc::gen::inRange(0, 3) != 0) continue;
      const int v = *rc::gen::weightedElement<int>({{5, 0}, {5, 1}, {1, 2}, {1, 3}});
      const double value = j == 3 ? *rc::gen::inRange(0, 10) / 10.0 : v;
      row[j] = v == 2   ? Sample{0, Status::stale}
               : v == 3 ? Sample{std::nan(""), Status::ok}
                        : Sample{value, Status::ok};
    }
    trace.push_back(row);
  }
  return trace;
}

// The batch path reports exactly what the step path reports, when the step path reports it:
// verdicts, test records (latching, enables, limit-check tests) and limit-check states, over
// random formulas and traces with stale and erroneous inputs, blocks of 1, blocks that do not
// divide the trace and blocks longer than the engine's own, finish() after a partial block.
RC_GTEST_PROP(MonitorBatch, StepBlockReportsWhatStepReportsAndWhen, ()) {
  const std::string f0 = gen_fast_path_formula(*rc::gen::inRange(1, 5), false);
  const std::string f1 = gen_formula(*rc::gen::inRange(1, 4));
  const Spec spec = parse_ok(
      "INPUT p, q, r: bool; x: float stale 2;\n"
      "WATCHPOINTS hot: x > 0.5; rising: rate(x) > 0;\n"
      "ACTIONPOINTS alarm: hot && rising persist 2; either: hot || p;\n"
      "FTSPEC\n  f0: " +
      f0 + ";\n  f1: " + f1 +
      ";\n  f2: G[0,3] (movavg(x, 3) > 0.4) || H[2] hot;\n  f3: p;\n"
      "TESTS\n  t.f0: f0;\n  t.f1: f1 latch;\n  t.f2: f2 while q;\n  t.f3: f3 while hot;\n"
      "  t.alarm: alarm latch;\n  t.hot: hot while r;\n  t.either: either;\n");
  RC_ASSERT(spec.formulas.size() == 4u);
  const auto trace = gen_trace_with_errors();
  const auto blocks = gen_blocks();
  const Reported step = run_reporting(spec, trace, {});
  const Reported batch = run_reporting(spec, trace, blocks);
  RC_ASSERT(step.verdicts == batch.verdicts);
  RC_ASSERT(step.records == batch.records);
  for (const auto& [steps, states] : batch.lc) RC_ASSERT(step.lc.at(steps) == states);
}

TEST(MonitorBatch, VerdictsOfABlockComeInStepOrderWithTheirDecisionSteps) {
  const Spec spec = parse_ok("INPUT p: bool;\nFTSPEC g: G[0,5] p; f: F[0,5] p;\n");
  std::vector<Row> trace(8, Row{{1, Status::ok}});
  trace[2] = Row{{0, Status::ok}};
  auto mon = Monitor::create(spec);
  ASSERT_TRUE(mon.has_value());
  mon->step_block(rows_of(trace, 0, 8), 8);
  std::vector<std::tuple<std::uint32_t, std::int64_t, Truth, std::int64_t>> got;
  for (const auto& v : mon->verdicts()) got.emplace_back(v.formula, v.step, v.truth, v.decided);
  // f true at once wherever p is; g false for 0..2 when p fails at step 2; F's witness for step
  // 2 is step 3
  const std::vector<std::tuple<std::uint32_t, std::int64_t, Truth, std::int64_t>> want = {
      {1, 0, Truth::yes, 0}, {1, 1, Truth::yes, 1}, {0, 0, Truth::no, 2},  {0, 1, Truth::no, 2},
      {0, 2, Truth::no, 2},  {1, 2, Truth::yes, 3}, {1, 3, Truth::yes, 3}, {1, 4, Truth::yes, 4},
      {1, 5, Truth::yes, 5}, {1, 6, Truth::yes, 6}, {1, 7, Truth::yes, 7}};
  EXPECT_EQ(got, want);
}

// Without tests every step's record is complete, and empty, at that step: step() hands out one
// a step, step_block() one per row with its own decided step, finish() none.
TEST(MonitorBatch, WithoutTestsEveryStepHasAnEmptyRecordDecidedAtThatStep) {
  const Spec spec = parse_ok("INPUT p: bool;\nFTSPEC g: G[0,5] p;\n");
  const std::vector<Row> trace(150, Row{{1, Status::ok}});
  for (const bool batch : {false, true}) {
    auto mon = Monitor::create(spec);
    ASSERT_TRUE(mon.has_value());
    std::vector<std::pair<std::int64_t, std::int64_t>> got;
    auto collect = [&] {
      for (const auto& r : mon->test_records()) {
        EXPECT_TRUE(r.results.empty());
        got.emplace_back(r.step, r.decided);
      }
    };
    const std::size_t blocks[] = {1, 64, 3, 70, 12};
    for (std::size_t at = 0, b = 0; at < trace.size(); ++b) {
      const std::size_t n = batch ? std::min(blocks[b % 5], trace.size() - at) : 1;
      mon->step_block(rows_of(trace, at, n), n);
      collect();
      at += n;
    }
    mon->finish();
    collect();
    std::vector<std::pair<std::int64_t, std::int64_t>> want;
    for (std::int64_t i = 0; i < 150; ++i) want.emplace_back(i, i);
    EXPECT_EQ(got, want) << (batch ? "step_block" : "step");
  }
}

// A horizon beyond the engine's 32-bit counts is rejected by create(), before any ring is sized,
// with the formula's place; the formula beside it is not named. The parser's bounds (intervals
// of 1,000,000 steps, kMaxExpressionDepth levels) keep a parsed formula far inside it, so the
// spec is built by hand here, as a program may: one G of 3,000,000,000 steps. A release build
// would otherwise overflow the counts silently.
TEST(MonitorMemory, AFormulaLookingTooFarAheadIsRejected) {
  Spec spec = parse_ok("INPUT p: bool;\nFTSPEC ok: G[0,1000] p;\nfar: G[0,1000] p;\n");
  Expr far = *spec.formulas[1].expr;
  far.hi = 3'000'000'000u;
  spec.formulas[1].expr = std::make_shared<const Expr>(std::move(far));
  const auto mon = Monitor::create(spec);
  ASSERT_FALSE(mon.has_value());
  EXPECT_EQ(mon.error().kind, core::ErrorKind::invalid);
  const std::string all = mon.error().details.format_all();
  EXPECT_NE(all.find("formula far looks 3000000000 steps ahead"), std::string::npos) << all;
  EXPECT_EQ(all.find("formula ok"), std::string::npos) << all;
  EXPECT_NE(all.find("test.mon:3:"), std::string::npos) << all;  // the formula's line
}

// The state is bounded by the horizons, but a nest of long windows needs about depth^2 / 2 times
// the window: 60 nested G[0,1000000] would need about 1.8 GB. create() says so (and how much)
// instead of failing the allocation; 5 of them (about 20 MB) are created.
TEST(MonitorMemory, AFormulaNeedingTooMuchStateIsRejected) {
  auto nested = [](int n) {
    std::string s;
    for (int i = 0; i < n; ++i) s += "G[0,1000000] ";
    return "INPUT p: bool;\nFTSPEC f: " + s + "p;\n";
  };
  const auto big = Monitor::create(parse_ok(nested(60)));
  ASSERT_FALSE(big.has_value());
  EXPECT_EQ(big.error().kind, core::ErrorKind::invalid);
  EXPECT_NE(big.error().message.find("MiB of state, more than the 1024 MiB"), std::string::npos)
      << big.error().message;
  const auto small = Monitor::create(parse_ok(nested(5)));
  ASSERT_TRUE(small.has_value()) << small.error().message;
  EXPECT_EQ(small->horizon(0), 5'000'000);
}

TEST(MonitorMemory, StateDoesNotGrowWithTheTrace) {
  auto spec = parse_spec("INPUT p, q: bool;\nFTSPEC f: G[0,100] (p U[0,50] q);\n", "m.mon");
  ASSERT_TRUE(spec.has_value());
  auto m = Monitor::create(*spec);
  const std::size_t before = m->formula_memory_bytes(0);
  for (int i = 0; i < 5000; ++i)
    m->step(Row{{i % 7 != 0 ? 1.0 : 0.0, Status::ok}, {i % 13 == 0 ? 1.0 : 0.0, Status::ok}});
  EXPECT_EQ(m->formula_memory_bytes(0), before);
  EXPECT_EQ(m->horizon(0), 150);
  EXPECT_LT(before, 8192u);  // a few rings of 2^9 verdicts (256 of them a block's), 4 nodes
}

}  // namespace
}  // namespace haven::monitor
