#pragma once
// The monitor: one small engine doing the paper's limit checks (cFS LC), preprocessing (R2U2
// PRE) and temporal logic (R2U2), Sections 2.3–2.4, and turning the results into FML test
// results (PASS / FAIL / UNKNOWN) for the diagnosis.
//
// Contract:
//  * `step(inputs)` is one tick of the monitor clock (1 Hz on board); time is the step count,
//    nothing reads a clock. Each call costs O(size of the spec) amortised and allocates nothing
//    once warm; memory is fixed at creation and bounded by each formula's horizon, never by the
//    length of the trace.
//  * `step_block(rows, n)` (recorded traces) is n steps at once and reports exactly what n
//    step() calls would, each verdict and record stamped with the step that decided it
//    (`decided`), only sooner per step: the engine runs each operator over a block of steps in
//    one loop. step() is a block of one; both share every kernel.
//  * Verdicts are exact and three-valued (Kleene logic; a stale or erroneous input makes the
//    atoms over it unknown). Every operator emits its verdicts in step order, each as soon as
//    the verdicts of its operands decide it: G false at the first violation, F true at the first
//    witness, otherwise when the window has closed. `finish()` ends the trace: whatever is still
//    undecided (a window reaching past the end) is unknown.
//  * Test results: a formula true → PASS, false → FAIL, unknown → UNKNOWN; an actionpoint or
//    watchpoint TRUE → FAIL, FALSE → PASS, STALE/ERROR → UNKNOWN. A test with an enable (`while`,
//    or an active FML test's procedure signal) is UNKNOWN while its enable is not true. A
//    latching test stays FAIL once it has failed. A record for step i is complete when every
//    test's result for step i is known; records come out in step order.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/monitor/spec.hpp"
#include "haven/monitor/truth.hpp"

namespace haven::monitor {

struct FormulaVerdict {
  std::uint32_t formula = 0;  // index into Spec::formulas
  Truth truth = Truth::unknown;
  std::int64_t step = 0;
  // The step that decided it: the step() whose verdicts() reports it (finish(): steps()).
  std::int64_t decided = 0;
};

enum class TestResult : std::uint8_t { pass, fail, unknown };
std::string_view to_string(TestResult r);  // "PASS" / "FAIL" / "UNKNOWN"

struct TestRecord {
  std::int64_t step = 0;
  std::int64_t decided = 0;         // the step that completed it, as FormulaVerdict::decided
  std::vector<TestResult> results;  // one per Monitor::test_ids()
};

// Checks the spec's TESTS bindings against a compiled model: unknown test ids (with a
// did-you-mean), active tests without an enable. Errors and warnings, located in the spec.
core::Diagnostics validate_bindings(const Spec& spec, const fml::CompiledModel& model);

class Monitor {
 public:
  // Compiles a parsed spec. With a model, the bindings are validated against it (problems are
  // ErrorKind::invalid), every model test gets a result (unbound ones UNKNOWN), active tests are
  // enabled by their `while` signal or else by the input `ad_active_<procedure id>`, and the
  // model's latching flags apply. Without a model, the bound tests are reported in spec order.
  // A formula looking more than 2,147,483,390 steps ahead is ErrorKind::invalid (parse_spec's
  // bounds keep every parsed one far inside; a spec built by hand must also keep its nesting
  // within kMaxExpressionDepth, as the compiler recurses over it).
  static core::Result<Monitor> create(const Spec& spec, const fml::CompiledModel* model = nullptr);

  Monitor(Monitor&&) noexcept;
  Monitor& operator=(Monitor&&) noexcept;
  ~Monitor();

  // One step: inputs[j] is this step's sample of spec input j (ok = a new value, error = a
  // NaN, stale = nothing arrived this step; the held value is used until its staleness limit).
  void step(std::span<const Sample> inputs);
  // `count` steps at once, for recorded traces: rows holds count rows of rows.size() / count
  // samples each, in step order. Exactly as count calls of step(): verdicts() and
  // test_records() then hold everything those calls would have reported, in the same order,
  // with the same `decided` steps (so the caller sees when each verdict was decided, though it
  // learns of it only after the block). Faster per step than step(): the engine evaluates each
  // operator over many steps in one loop. Costs O(count) for the reported verdicts and records;
  // the engine's own memory does not depend on count.
  void step_block(std::span<const Sample> rows, std::size_t count);
  // Ends the trace. No step() or step_block() may follow.
  void finish();

  std::int64_t steps() const;
  // What the last step(), step_block() or finish() decided.
  const std::vector<FormulaVerdict>& verdicts() const;
  const std::vector<TestRecord>& test_records() const;
  // The limit-check states of the last step taken (after step_block(): its last row).
  LcState watchpoint_state(std::size_t i) const;
  LcState actionpoint_state(std::size_t i) const;

  const std::vector<std::string>& test_ids() const;
  // Future horizon of a formula in steps: its verdict for step i is decided by step i + horizon.
  std::int64_t horizon(std::size_t formula) const;
  // Bytes of engine state a formula holds (its operators' buffers and counters).
  std::size_t formula_memory_bytes(std::size_t formula) const;

 private:
  struct Impl;
  explicit Monitor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace haven::monitor
