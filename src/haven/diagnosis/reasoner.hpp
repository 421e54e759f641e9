#pragma once
// The Diagnostic Reasoner over a compiled FML model (shared/design/diagnosis.md, items 1–7).
//
// Two ways in:
//   * diagnose(model, input, limits): a pure function, values in, Diagnosis out.
//   * Reasoner: the on-board state (results, latches, running procedures, mode) kept between
//     cycles, with an incremental update when one test result changes. Its label sets after
//     any sequence of updates equal those of a full recomputation from the same state.
//
// Cost (F faults, W = ⌈F/64⌉ words, T tests, T_f failed tests):
//   full labels + single-fault candidates: O(T·W); one-test update: O(|cover(t)| + T_f·W);
//   ambiguity groups: O(T·w_s + S·log S) with w_s the words that hold a suspect, S suspects;
//   minimal diagnoses: bounded by DiagnosisLimits::node_budget.
// No I/O, no clock, no exceptions: time arrives as a parameter.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "haven/core/bitset.hpp"
#include "haven/core/error.hpp"
#include "haven/diagnosis/diagnosis.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::diagnosis {

struct DiagnosisInput {
  std::size_t mode = 0;
  std::vector<Observation> observations;        // per test; missing tail entries are UNKNOWN
  std::vector<ProcedureRef> active_procedures;  // procedures running now
  double t_s = 0;
};

// The closed-form label sets of diagnosis.md, as bitsets over faults.
struct LabelSets {
  core::Bitset good, bad, suspect, unknown;
  core::Bitset single_fault;                    // SF = (∩ cover(t), t failed) \ GOOD
  std::vector<std::size_t> inconsistent_tests;  // failed tests with C_t = ∅, ascending
  friend bool operator==(const LabelSets&, const LabelSets&) = default;
};

// Checks that the model's matrices fit its tests and faults, that `mode` exists and that the
// procedure references are valid: usage error otherwise.
core::Result<void> check_input(const fml::CompiledModel& model, const DiagnosisInput& input);

// The effective result of every test: UNKNOWN when the test is not observable in `mode` or is
// an active test that no running procedure enables. (Latching is state: see Reasoner.)
std::vector<TestResult> effective_results(const fml::CompiledModel& model, std::size_t mode,
                                          std::span<const Observation> observations,
                                          std::span<const ProcedureRef> active_procedures);

// Labels, single-fault candidates and inconsistent tests from effective results in one matrix.
LabelSets compute_labels(const fml::ModeMatrix& matrix, std::size_t fault_count,
                         std::span<const TestResult> effective);

// The same into `out`, reusing its storage: no allocation once `out` has been filled for a
// model of the same size and its list of inconsistent tests has the capacity. `failed` is
// scratch; on return it holds the failed tests, ascending.
void compute_labels(const fml::ModeMatrix& matrix, std::size_t fault_count,
                    std::span<const TestResult> effective, LabelSets& out,
                    std::vector<std::size_t>& failed);

// The SUSPECT faults partitioned by their row restricted to the tests with a known result,
// each group with the procedures that split it, ranked. (A suspect is covered by no passed
// test — it would be GOOD — so the known row is its row on the failed tests plus zeros: only
// the failed tests are read.)
std::vector<AmbiguityGroup> ambiguity_groups(const fml::CompiledModel& model, std::size_t mode,
                                             const LabelSets& labels,
                                             std::span<const TestResult> effective);

// Ambiguity groups as one flat partition (what the Diagnoser fills without a vector per group):
// group g's faults are members[offsets[g], offsets[g + 1]), ascending, groups ordered by their
// first fault. The vectors keep their storage between runs; only `count` groups are valid.
struct GroupPartition {
  std::size_t count = 0;
  std::vector<std::size_t> members;         // the suspects, group after group
  std::vector<std::uint32_t> offsets;       // count + 1 valid entries, offsets[0] = 0
  std::vector<double> entropy_bits;         // per group; read only for groups of ≥ 2 (a single
                                            // fault's entropy is 0 by definition, never stored)
  std::vector<RankedProcedure> procedures;  // all groups' ranked procedures, group after group
  std::vector<std::uint32_t> procedure_offsets;  // count + 1 entries, or empty: no procedures
};

// A read-only view of a GroupPartition: groups()[g] reads like an AmbiguityGroup, spans into
// the partition (valid until the next run of the Diagnoser that owns it).
class GroupsView {
 public:
  struct Group {
    std::span<const std::size_t> faults;  // ascending
    double entropy_bits = 0;
    std::span<const RankedProcedure> procedures;  // best score first
    AmbiguityGroup to_value() const;              // a copy with its own vectors
  };
  class Iterator {
   public:
    Iterator(const GroupsView* view, std::size_t g) : view_(view), g_(g) {}
    Group operator*() const { return (*view_)[g_]; }
    Iterator& operator++() {
      ++g_;
      return *this;
    }
    friend bool operator==(const Iterator&, const Iterator&) = default;

   private:
    const GroupsView* view_;
    std::size_t g_;
  };

  explicit GroupsView(const GroupPartition& partition) : p_(&partition) {}
  std::size_t size() const { return p_->count; }
  bool empty() const { return p_->count == 0; }
  Group operator[](std::size_t g) const {
    const std::uint32_t begin = p_->offsets[g], end = p_->offsets[g + 1];
    Group out{{p_->members.data() + begin, end - begin}, 0, {}};
    if (end - begin >= 2) out.entropy_bits = p_->entropy_bits[g];
    if (!p_->procedure_offsets.empty()) {
      const std::uint32_t pb = p_->procedure_offsets[g], pe = p_->procedure_offsets[g + 1];
      out.procedures = {p_->procedures.data() + pb, pe - pb};
    }
    return out;
  }
  Iterator begin() const { return {this, 0}; }
  Iterator end() const { return {this, p_->count}; }
  // Every group's faults, group after group (offsets()[g] is where group g starts).
  std::span<const std::size_t> members() const {
    return {p_->members.data(), p_->count == 0 ? 0 : p_->offsets[p_->count]};
  }
  std::span<const std::uint32_t> offsets() const { return {p_->offsets.data(), p_->count + 1}; }
  // The groups as values, equal element for element to what ambiguity_groups returns.
  std::vector<AmbiguityGroup> to_values() const;

 private:
  const GroupPartition* p_;
};

namespace detail {
// Two words on a 16-byte boundary: one aligned vector load in the small-model kernel.
struct alignas(16) WordPair {
  std::uint64_t word[2];
};
struct SmallKernel;  // reasoner.cpp
}  // namespace detail

// Labels, single-fault candidates, inconsistent tests and ambiguity groups from effective
// results — what compute_labels + ambiguity_groups give, element for element — with every
// buffer kept between calls: once warm, run() allocates nothing unless the number or sizes of
// the groups grow, or the model has refinement procedures to rank (each RankedProcedure holds
// vectors). The priors are read from the model once. For the on-board loop and the benchmark.
// The groups come out as one flat partition (GroupsView), not a vector per group: on the AOS
// hard case (every suspect its own group) writing one AmbiguityGroup per suspect was most of
// the time.
//
// Small models (≤ 128 faults: a D-matrix row fits two words) take a specialised kernel, built
// once per mode (memory ≈ 5× the mode's matrix; with ≤ 128 tests a fixed ~10 KiB — the union
// table padded to 128 tests, 512 hash slots — plus 32 bytes per test and per fault):
//   * GOOD from a table of the 16 unions of every 4 consecutive rows, indexed by the 4 PASS
//     bits of those tests: ⌈T/4⌉ independent lookups instead of one serial step per passed
//     test (the bit walk was the cost: ~2 cycles per passed test);
//   * with ≤ 128 tests too, BAD / SUSPECT / SF / inconsistent tests from whichever is shorter:
//     the failed tests (per test its residual conflict C_t, test-major) or the faults not GOOD
//     (per fault its column on the failed tests, counting per test "hit once / more" in two
//     test masks, fault-major) — the same sets either way; and the groups from the transposed
//     matrix: a suspect's signature is its column ANDed with the FAIL mask (two words), and
//     equal signatures are found by hashing the suspects in ascending order, so the groups
//     come out ordered by their first fault with their members ascending — no sort.
//     Cost O(T/4 + min(T_f, F_ng) + S) for labels, SF and groups.
// The small-model kernel with ≤ 128 tests exists twice: the portable build, and on x86-64 a
// build for AVX2 + BMI1/2 + POPCNT that the constructor selects when the CPU has them (the
// same code; 32 results per compare, popcnt, three-operand instructions).
// Kernel::portable keeps the small-model kernel but never the AVX2 build; Kernel::generic
// forces the word-loop path for any size (the reference the kernels are tested against).
class Diagnoser {
 public:
  enum class Kernel : std::uint8_t { automatic, portable, generic };

  explicit Diagnoser(const fml::CompiledModel& model, Kernel kernel = Kernel::automatic);
  // Precondition: mode < model.matrices.size(), effective.size() == model.tests.size().
  void run(std::size_t mode, std::span<const TestResult> effective);
  const LabelSets& labels() const { return labels_; }
  GroupsView groups() const { return GroupsView(groups_); }
  std::span<const std::size_t> failed_tests() const {  // ascending
    return {failed_.data(), failed_count_};
  }
  // Whether run() takes the small-model label kernel / group kernel (for the tests).
  bool small_labels() const { return small_labels_; }
  bool small_groups() const { return small_groups_; }
  bool avx2() const { return avx2_; }  // run() takes the AVX2 build of the small kernel

  // Scratch of the group partition (public so that the free function can share the code).
  struct GroupScratch {
    std::vector<std::uint32_t> fault_of;  // suspect rank → fault
    std::vector<std::uint32_t> words;     // the words of the suspect set that hold a suspect
    std::vector<std::uint32_t> rank_of;   // fault → its rank among the suspects (suspects only)
    std::vector<std::uint64_t> sig;       // per suspect: its row on the failed tests
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // (one-word sig, rank)
    std::vector<std::uint32_t> order;                            // ranks sorted by sig
    std::vector<std::array<std::uint32_t, 3>> runs;  // (first fault, begin, end) in order
  };

 private:
  friend struct detail::SmallKernel;
  void load_mode(std::size_t mode);
  void run_general(std::size_t mode, std::span<const TestResult> effective);

  const fml::CompiledModel* model_;
  std::vector<double> priors_;
  bool small_labels_ = false;
  bool small_groups_ = false;
  bool avx2_ = false;
  // The small-model kernel run() takes (≤ 128 faults and tests), or null: the general path.
  void (*small_run_)(Diagnoser&, std::size_t, std::span<const TestResult>) = nullptr;
  std::size_t rows_mode_ = static_cast<std::size_t>(-1);  // the mode rows_ holds
  std::vector<core::Bitset::Word> rows_;  // its D-matrix, row t at t·⌈F/64⌉ (contiguous)
  // Small kernel: pass_table_[(c·16 + m)·W + w] = word w of the union of the rows 4c + i with
  // bit i of m set (tests > 128 only); with ≤ 128 tests the same table as pairs, padded to 32
  // chunks (pass_pairs_[c·16 + m]), the rows as pairs, and column_pairs_[f] = fault f's column
  // (bit t of word t/64: D[t][f]).
  std::vector<core::Bitset::Word> pass_table_;
  std::vector<detail::WordPair> pass_pairs_;
  std::vector<detail::WordPair> row_pairs_;
  std::vector<detail::WordPair> column_pairs_;
  std::vector<std::size_t> inconsistent_;  // scratch: room for every test
  std::vector<std::uint64_t> fail_words_;  // the FAIL tests of the last run, ≥ 2 words
  // Signature hash → (generation << 8 | group): a slot is empty unless it holds this run's
  // generation, so no run clears the table (all of it only when the generation wraps).
  std::vector<std::uint32_t> slots_;
  std::uint32_t generation_ = 0;
  std::vector<detail::WordPair> group_sig_;   // per group: its signature
  std::vector<std::uint32_t> group_of_;       // per suspect rank: its group
  std::vector<std::uint32_t> group_size_;     // per group: its number of members
  std::vector<std::size_t> members_scratch_;  // suspects in ascending order, before regrouping
  LabelSets labels_;
  std::vector<std::size_t> failed_;  // room for every test; the first failed_count_ are valid
  std::size_t failed_count_ = 0;
  GroupScratch scratch_;
  GroupPartition groups_;
};

struct DiagnosesResult {
  std::vector<MinimalDiagnosis> diagnoses;  // best first
  EnumerationStatus status = EnumerationStatus::complete;
  std::size_t nodes = 0;
};

// The minimal hitting sets of the residual conflicts C_t (non-empty ones), enumerated by
// cardinality up to limits.max_cardinality, at most limits.max_diagnoses, within
// limits.node_budget search nodes. `priors` per fault (nullopt → kDefaultPrior).
DiagnosesResult minimal_diagnoses(const fml::ModeMatrix& matrix, const LabelSets& labels,
                                  std::span<const TestResult> effective,
                                  std::span<const double> priors, const DiagnosisLimits& limits);
// The conflicts given directly (each a bitset over the same faults); empty ones are ignored.
// After dropping supersets and taking the forced singletons, the conflicts are split into
// connected parts (conflicts that share no fault, transitively, are independent: a minimal
// diagnosis is one minimal hitting set per part) and each part is searched on its own;
// `split_components = false` searches them as one (the reference the split is tested against).
DiagnosesResult minimal_hitting_sets(std::span<const core::Bitset> conflicts,
                                     std::span<const double> priors, const DiagnosisLimits& limits,
                                     bool split_components = true);

// Per fault: its prior, or kDefaultPrior, clamped into (0, 1).
std::vector<double> fault_priors(const fml::CompiledModel& model);

// Component roll-up over the faults of each component's subtree: BAD if any is BAD, else
// SUSPECT if any is SUSPECT, else GOOD if there is at least one and all are GOOD, else UNKNOWN.
std::vector<Label> component_labels(const fml::CompiledModel& model,
                                    std::span<const FaultHealth> faults);

// Everything: labels, flags, components, groups, diagnoses, inconsistent tests.
// Precondition: check_input(model, input) succeeded.
Diagnosis diagnose(const fml::CompiledModel& model, const DiagnosisInput& input,
                   const DiagnosisLimits& limits = {});

// The on-board reasoner: keeps the results between cycles and updates the labels
// incrementally. Holds a reference to the model, which must outlive it (models are immutable
// after compilation). Indices passed in must be valid (asserted).
class Reasoner {
 public:
  explicit Reasoner(const fml::CompiledModel& model, std::size_t mode = 0);

  // A mode switch changes the D-matrix: full recomputation.
  void set_mode(std::size_t mode);
  // One test's new raw result. A latching test that FAILs stays FAIL until clear_latch().
  void set_result(std::size_t test, Observation observation);
  void clear_latch(std::size_t test);
  // The procedures running now; their active tests count only while they run.
  void set_active_procedures(std::vector<ProcedureRef> procedures);

  std::size_t mode() const { return mode_; }
  const LabelSets& labels() const { return labels_; }
  const std::vector<TestResult>& effective_results() const { return effective_; }
  bool latched(std::size_t test) const { return latched_[test]; }

  // The full Diagnosis of the current state (groups and diagnoses computed now).
  Diagnosis diagnose(double t_s, const DiagnosisLimits& limits = {}) const;

 private:
  TestResult effective_of(std::size_t test) const;
  void apply(std::size_t test, TestResult now);  // moves one test's effective result
  void recompute_all();
  void recompute_failed();  // everything that depends on the failed tests and GOOD

  const fml::CompiledModel* model_;
  std::size_t mode_;
  std::vector<Observation> raw_;
  std::vector<bool> latched_;
  std::vector<bool> enabled_;  // per test: some running procedure enables it
  std::vector<ProcedureRef> active_;
  std::vector<TestResult> effective_;
  std::vector<std::uint32_t> pass_count_;  // per fault: passed tests covering it
  std::vector<std::size_t> failed_;        // failed tests, ascending
  LabelSets labels_;
};

}  // namespace haven::diagnosis
