#pragma once
// A monitor specification: the C2PO subset of docs/formats/monitor-spec.md plus haven's limit
// checker and test bindings. Produced by parse_spec (parse.hpp), already resolved and type
// checked: names point at declarations by index, macros are expanded.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "haven/core/diagnostic.hpp"
#include "haven/monitor/truth.hpp"

namespace haven::monitor {

enum class Op : std::uint8_t {
  // leaves
  number,
  boolean,
  signal,
  watchpoint,
  actionpoint,
  tau,
  // arithmetic
  neg,
  add,
  sub,
  mul,
  div,
  abs,
  // comparisons
  eq,
  ne,
  lt,
  le,
  gt,
  ge,
  // boolean
  not_op,
  and_op,
  or_op,
  xor_op,
  implies,
  iff,
  // future time
  always,
  eventually,
  until,
  release,
  // past time
  historically,
  once,
  since,
  trigger,
  // preprocessing filter
  call,
};

std::string_view op_name(Op op);  // "G", "&&", "abs", …
bool is_future(Op op);
bool is_past(Op op);
bool is_temporal(Op op);

struct Expr;
using ExprPtr = std::shared_ptr<const Expr>;

struct Expr {
  Op op = Op::number;
  core::SourceLocation where;
  bool is_bool = false;          // boolean-valued (else numeric)
  bool temporal = false;         // contains a temporal operator
  bool future = false;           // contains a future-time operator
  double number = 0;             // number / boolean literal; filter: unused
  std::size_t index = 0;         // signal / watchpoint / actionpoint index
  std::uint32_t lo = 0, hi = 0;  // temporal interval [lo, hi] in steps
  std::string name;              // filter name (call)
  std::vector<double> params;    // filter parameters (call)
  std::vector<ExprPtr> args;     // operands; for a call, its signal arguments
  std::uint32_t depth = 1;       // levels down to the deepest leaf, macros expanded (1: a leaf)
};

struct InputDecl {
  std::string name;
  SignalType type = SignalType::real;
  // A sample older than this many steps is stale (0: it must arrive every step).
  std::int64_t stale_after_steps = 0;
  core::SourceLocation where;
};

struct Formula {
  std::string label;  // given label, or its index among formulas ("0", "1", …)
  ExprPtr expr;
  bool past_section = false;  // declared in PTSPEC
  core::SourceLocation where;
};

struct Watchpoint {
  std::string name;
  ExprPtr expr;  // boolean, non-temporal
  core::SourceLocation where;
};

struct Actionpoint {
  std::string name;
  ExprPtr expr;               // boolean over watchpoints/signals, non-temporal
  std::uint32_t persist = 1;  // TRUE only after this many TRUE samples in a row
  core::SourceLocation where;
};

enum class SourceKind : std::uint8_t { formula, watchpoint, actionpoint };

struct Binding {
  std::string test_id;  // FML test id (dotted path)
  SourceKind kind = SourceKind::formula;
  std::size_t source = 0;  // index into formulas / watchpoints / actionpoints
  std::string source_name;
  std::optional<std::string> enable_name;  // `while NAME`: evaluated only while NAME is true
  ExprPtr enable;      // the enable expression (boolean, non-temporal), when given
  bool latch = false;  // a FAIL stays FAIL
  core::SourceLocation where;
};

struct Spec {
  std::string file;
  std::vector<InputDecl> inputs;
  std::vector<Formula> formulas;
  std::vector<Watchpoint> watchpoints;
  std::vector<Actionpoint> actionpoints;
  std::vector<Binding> bindings;

  std::optional<std::size_t> input_index(std::string_view name) const;
};

}  // namespace haven::monitor
