#pragma once
// The value types of the Diagnostic Reasoner's output: what the planner (the Decision Maker)
// reads as its health input. Types only; the reasoner that fills them is in reasoner.hpp.
//
// Every fault, test, component and procedure is addressed by its index in the compiled model
// (fml::CompiledModel); ids are looked up there for output. Vectors indexed "per fault" have
// model.faults.size() entries, and so on. All lists are sorted (see each field), so that the
// same inputs give the same Diagnosis, element for element.
//
// Semantics (shared/design/diagnosis.md): with cover(t) the faults test t detects in the
// current mode and r(t) its effective result,
//   GOOD    = ∪ cover(t) over r(t) = PASS
//   C_t     = cover(t) \ GOOD for r(t) = FAIL            (the residual conflict)
//   BAD     = { f : some failed t has C_t = {f} }
//   SUSPECT = (∪ C_t) \ BAD
//   UNKNOWN = the rest.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "haven/fml/compiled_model.hpp"

namespace haven::diagnosis {

// The outcome of one test, as the monitor reports it.
enum class TestResult : std::uint8_t { unknown, pass, fail };

enum class Label : std::uint8_t { good, bad, suspect, unknown };

// "PASS", "FAIL", "UNKNOWN" / "GOOD", "BAD", "SUSPECT", "UNKNOWN": the spellings of the result
// files and of the JSON output.
std::string_view to_string(TestResult result);
std::string_view to_string(Label label);
// Exactly "PASS", "FAIL" or "UNKNOWN"; nullopt otherwise.
std::optional<TestResult> parse_test_result(std::string_view text);

// One test's latest result and the time it was produced (seconds, any fixed epoch).
struct Observation {
  TestResult result = TestResult::unknown;
  double t_s = 0;
  friend bool operator==(const Observation&, const Observation&) = default;
};

// A refinement procedure: model.refinements[refinement].procedures[procedure].
struct ProcedureRef {
  std::size_t refinement = fml::kNone;
  std::size_t procedure = fml::kNone;
  friend bool operator==(const ProcedureRef&, const ProcedureRef&) = default;
  friend auto operator<=>(const ProcedureRef&, const ProcedureRef&) = default;
};

struct FaultHealth {
  Label label = Label::unknown;
  // {f} alone explains every failed test and no passed test sees f:
  // f ∈ (∩ cover(t) over failed t) \ GOOD. Empty when no test failed.
  bool single_fault_candidate = false;
  // f belongs to at least one of Diagnosis::diagnoses.
  bool in_minimal_diagnosis = false;
  // SUSPECT, yet in no minimal diagnosis of cardinality ≤ the cap. Only set when the
  // enumeration was complete (otherwise it cannot be known and stays false).
  bool redundant = false;
  friend bool operator==(const FaultHealth&, const FaultHealth&) = default;
};

// A procedure that can split an ambiguity group, with its expected information gain.
struct RankedProcedure {
  ProcedureRef procedure;
  // H(A) − Σ_o P(o)·H(A_o), in bits, with the group's normalised priors.
  double information_gain_bits = 0;
  double cost = 1;   // the procedure's cost, as in the model
  double score = 0;  // information_gain_bits / cost
  // The mode whose D-matrix predicted the outcomes: the current mode if the procedure may run
  // in it, else the first mode the procedure requires.
  std::size_t predicted_mode = fml::kNone;
  // The predicted split: one list of faults (ascending) per distinct outcome of the
  // procedure's tests, lists ordered by their first fault. Always ≥ 2 lists.
  std::vector<std::vector<std::size_t>> outcomes;
  friend bool operator==(const RankedProcedure&, const RankedProcedure&) = default;
};

// Suspects that the observed (known) test results cannot tell apart: identical D-matrix rows
// restricted to the tests with a known effective result.
struct AmbiguityGroup {
  std::vector<std::size_t> faults;  // ascending; groups are ordered by their first fault
  double entropy_bits = 0;          // H(A) with normalised priors (uniform without priors)
  // Every procedure of the model that would split this group, best score first (ties: lower
  // refinement, then procedure index). Procedures that cannot split it are not listed.
  std::vector<RankedProcedure> procedures;
  friend bool operator==(const AmbiguityGroup&, const AmbiguityGroup&) = default;
};

// A minimal hitting set of the residual conflicts: a smallest-by-inclusion set of faults that
// explains every failed test (that anything can explain).
struct MinimalDiagnosis {
  std::vector<std::size_t> faults;  // ascending
  // ln Π_{f∈D} p_f / (1 − p_f): the prior odds of "exactly D is faulty" against "nothing is",
  // with independent fault priors (kDefaultPrior where the model gives none).
  double log_prior_odds = 0;
  // The prior probability of D normalised over the listed diagnoses (they sum to 1).
  double probability = 0;
  friend bool operator==(const MinimalDiagnosis&, const MinimalDiagnosis&) = default;
};

enum class EnumerationStatus : std::uint8_t {
  complete,          // every minimal diagnosis of cardinality ≤ the cap is listed
  budget_exhausted,  // the node budget or the count cap cut the enumeration
};
std::string_view to_string(EnumerationStatus status);

// Bounds of the minimal-diagnosis enumeration (house rule 4: a budget, not a clock).
struct DiagnosisLimits {
  std::size_t max_cardinality = 3;
  std::size_t max_diagnoses = 100;
  std::size_t node_budget = 100'000;  // search nodes over all cardinality levels
  friend bool operator==(const DiagnosisLimits&, const DiagnosisLimits&) = default;
};

// The prior used for a fault the model gives none.
inline constexpr double kDefaultPrior = 0.01;

struct Diagnosis {
  std::size_t mode = 0;                         // index into model.modes
  double t_s = 0;                               // the time the diagnosis was asked for
  std::vector<ProcedureRef> active_procedures;  // sorted

  // Per test: the result the reasoner used — UNKNOWN for a test not observable in this mode
  // or an active test whose procedure is not running; FAIL for a latched test.
  std::vector<TestResult> effective_results;

  std::vector<FaultHealth> faults;  // per fault
  std::vector<Label> components;    // per component: roll-up over the faults of its subtree

  std::vector<AmbiguityGroup> groups;  // partition of the SUSPECT faults

  std::vector<MinimalDiagnosis> diagnoses;  // best first (log_prior_odds desc, then size, ids)
  EnumerationStatus diagnoses_status = EnumerationStatus::complete;
  DiagnosisLimits limits;
  std::size_t diagnosis_nodes = 0;  // search nodes spent

  // Failed tests with C_t = ∅: nothing not exonerated can explain them (false alarm,
  // unmodelled fault or model error). Ascending.
  std::vector<std::size_t> inconsistent_tests;

  friend bool operator==(const Diagnosis&, const Diagnosis&) = default;
};

}  // namespace haven::diagnosis
