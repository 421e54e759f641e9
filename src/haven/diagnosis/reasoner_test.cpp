#include "haven/diagnosis/reasoner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/diagnosis/test_model.hpp"

namespace haven::diagnosis {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using testing::model_from_rows;

constexpr TestResult P = TestResult::pass;
constexpr TestResult F = TestResult::fail;
constexpr TestResult U = TestResult::unknown;
constexpr Label G = Label::good;
constexpr Label B = Label::bad;
constexpr Label S = Label::suspect;
constexpr Label N = Label::unknown;

DiagnosisInput input_of(std::vector<TestResult> results, std::size_t mode = 0) {
  DiagnosisInput in;
  in.mode = mode;
  for (TestResult r : results) in.observations.push_back({r, 0});
  return in;
}

std::vector<Label> labels_of(const Diagnosis& d) {
  std::vector<Label> out;
  for (const auto& h : d.faults) out.push_back(h.label);
  return out;
}

std::vector<std::vector<std::size_t>> diagnosis_sets(const Diagnosis& d) {
  std::vector<std::vector<std::size_t>> out;
  for (const auto& x : d.diagnoses) out.push_back(x.faults);
  return out;
}

// The AOS manual's reference matrix: rows F1..F5 over tests T1..T4.
const std::vector<std::string> kAosRows = {"1111", "0110", "0110", "0001", "0010"};

TEST(Reasoner, AosReferenceCaseOnePassesAllButTheFifth) {
  const auto model = model_from_rows(kAosRows);
  const Diagnosis d = diagnose(model, input_of({P, P, F, P}));
  EXPECT_THAT(labels_of(d), ElementsAre(G, G, G, G, B));
  EXPECT_THAT(diagnosis_sets(d), ElementsAre(ElementsAre(4)));
  EXPECT_THAT(d.groups, IsEmpty());
  EXPECT_THAT(d.inconsistent_tests, IsEmpty());
  EXPECT_TRUE(d.faults[4].single_fault_candidate);
}

TEST(Reasoner, AosReferenceCaseTwoFlagsTheSuspectThatCannotExplainT2) {
  const auto model = model_from_rows(kAosRows);
  const Diagnosis d = diagnose(model, input_of({U, F, F, P}));
  EXPECT_THAT(labels_of(d), ElementsAre(G, S, S, G, S));
  // SF = {F2, F3}: F5 cannot explain T2, yet the AOS rule calls it SUSPECT.
  std::vector<bool> sf;
  for (const auto& h : d.faults) sf.push_back(h.single_fault_candidate);
  EXPECT_THAT(sf, ElementsAre(false, true, true, false, false));
  EXPECT_THAT(diagnosis_sets(d), ElementsAre(ElementsAre(1), ElementsAre(2)));
  EXPECT_EQ(d.diagnoses_status, EnumerationStatus::complete);
  EXPECT_TRUE(d.faults[4].redundant);
  EXPECT_FALSE(d.faults[1].redundant);
  // Known tests T2, T3, T4: F2 and F3 share (1,1,0); F5 has (0,1,0).
  ASSERT_EQ(d.groups.size(), 2u);
  EXPECT_THAT(d.groups[0].faults, ElementsAre(1, 2));
  EXPECT_THAT(d.groups[1].faults, ElementsAre(4));
  EXPECT_DOUBLE_EQ(d.groups[0].entropy_bits, 1.0);
}

TEST(Reasoner, AosReferenceCaseThreeMarksTheSecondFaultRedundant) {
  const auto model = model_from_rows({"11", "01"});
  const Diagnosis d = diagnose(model, input_of({F, F}));
  EXPECT_THAT(labels_of(d), ElementsAre(B, S));
  EXPECT_THAT(diagnosis_sets(d), ElementsAre(ElementsAre(0)));
  EXPECT_TRUE(d.faults[1].redundant);
  EXPECT_TRUE(d.faults[0].in_minimal_diagnosis);
}

TEST(Reasoner, FailedTestWhoseCoverIsExoneratedIsReportedInconsistent) {
  // T1 covers only F1, which T2 exonerates.
  const auto model = model_from_rows({"11", "00"});
  const Diagnosis d = diagnose(model, input_of({F, P}));
  EXPECT_THAT(d.inconsistent_tests, ElementsAre(0));
  EXPECT_THAT(labels_of(d), ElementsAre(G, N));
  EXPECT_THAT(d.diagnoses, IsEmpty());
  EXPECT_FALSE(d.faults[0].single_fault_candidate);
}

TEST(Reasoner, NoFailedTestMeansNoCandidatesAndNoDiagnoses) {
  const auto model = model_from_rows(kAosRows);
  const Diagnosis d = diagnose(model, input_of({P, U, U, U}));
  EXPECT_THAT(labels_of(d), ElementsAre(G, N, N, N, N));
  for (const auto& h : d.faults) EXPECT_FALSE(h.single_fault_candidate);
  EXPECT_THAT(d.diagnoses, IsEmpty());
}

TEST(Reasoner, ComponentsRollUpOverTheirSubtree) {
  auto model = model_from_rows({"10", "01", "00"});
  // C3 is the parent of C1 and C2; a fourth component has no fault.
  model.components[0].parent = 2;
  model.components[1].parent = 2;
  model.components.push_back({"C4", fml::kNone});
  const Diagnosis d = diagnose(model, input_of({F, P}));
  EXPECT_THAT(d.components, ElementsAre(B, G, B, N));
  const Diagnosis all_good = diagnose(model, input_of({P, P}));
  EXPECT_THAT(all_good.components, ElementsAre(G, G, N, N));  // C3 holds the unseen F3
}

TEST(Reasoner, ModeSwitchChangesTheMatrix) {
  auto model = model_from_rows({"1", "0"}, 2);
  model.matrices[1].cover[0].reset(0);
  model.matrices[1].cover[0].set(1);
  EXPECT_THAT(labels_of(diagnose(model, input_of({F}, 0))), ElementsAre(B, N));
  EXPECT_THAT(labels_of(diagnose(model, input_of({F}, 1))), ElementsAre(N, B));
  Reasoner r(model, 0);
  r.set_result(0, {F, 1});
  EXPECT_TRUE(r.labels().bad.test(0));
  r.set_mode(1);
  EXPECT_TRUE(r.labels().bad.test(1));
  EXPECT_FALSE(r.labels().bad.test(0));
}

TEST(Reasoner, TestNotObservableInTheModeIsUnknown) {
  auto model = model_from_rows({"1"});
  model.matrices[0].observable[0] = false;
  const Diagnosis d = diagnose(model, input_of({F}));
  EXPECT_THAT(d.effective_results, ElementsAre(U));
  EXPECT_THAT(labels_of(d), ElementsAre(N));
}

fml::CompiledModel model_with_procedure() {
  // F1..F3 over T1 (passive, sees all) and T2..T4 (active, one per fault).
  auto model = model_from_rows({"1100", "1010", "1001"});
  for (std::size_t t = 1; t < 4; ++t) model.tests[t].active = true;
  fml::Procedure check;
  check.id = "check";
  check.enables = {1, 2, 3};
  check.cost = 2;
  model.refinements.push_back({{0, 1, 2}, {check}});
  return model;
}

TEST(Reasoner, ActiveTestsCountOnlyWhileTheirProcedureRuns) {
  const auto model = model_with_procedure();
  DiagnosisInput in = input_of({F, F, P, P});
  const Diagnosis idle = diagnose(model, in);
  EXPECT_THAT(idle.effective_results, ElementsAre(F, U, U, U));
  EXPECT_THAT(labels_of(idle), ElementsAre(S, S, S));
  ASSERT_EQ(idle.groups.size(), 1u);
  ASSERT_EQ(idle.groups[0].procedures.size(), 1u);
  const RankedProcedure& rp = idle.groups[0].procedures[0];
  EXPECT_EQ(rp.procedure, (ProcedureRef{0, 0}));
  EXPECT_NEAR(rp.information_gain_bits, std::log2(3.0), 1e-12);
  EXPECT_NEAR(rp.score, std::log2(3.0) / 2, 1e-12);
  EXPECT_EQ(rp.outcomes.size(), 3u);

  in.active_procedures = {{0, 0}};
  const Diagnosis running = diagnose(model, in);
  EXPECT_THAT(labels_of(running), ElementsAre(B, G, G));
  EXPECT_THAT(running.groups, IsEmpty());
}

// The Diagnoser's flat group partition carries each group's ranked procedures and entropy,
// in every kernel, exactly as the value API's groups.
TEST(Reasoner, DiagnoserGroupsCarryTheRankedProcedures) {
  const auto model = model_with_procedure();
  const std::vector<TestResult> effective = {F, U, U, U};
  const LabelSets labels = compute_labels(model.matrices[0], model.faults.size(), effective);
  const std::vector<AmbiguityGroup> want = ambiguity_groups(model, 0, labels, effective);
  ASSERT_EQ(want.size(), 1u);
  ASSERT_EQ(want[0].procedures.size(), 1u);
  for (const auto kernel :
       {Diagnoser::Kernel::automatic, Diagnoser::Kernel::portable, Diagnoser::Kernel::generic}) {
    Diagnoser d(model, kernel);
    d.run(0, effective);
    EXPECT_EQ(d.groups().to_values(), want);
    ASSERT_EQ(d.groups().size(), 1u);
    EXPECT_THAT(d.groups()[0].faults, ElementsAre(0, 1, 2));
    EXPECT_NEAR(d.groups()[0].entropy_bits, std::log2(3.0), 1e-12);
    d.run(0, std::vector<TestResult>{P, U, U, U});  // nothing failed: no group
    EXPECT_TRUE(d.groups().empty());
  }
}

TEST(Reasoner, ProceduresAreRankedByGainPerCostAndNonSplittingOnesAreNotOffered) {
  // Four suspects seen by T1; T2 splits {F1,F2}/{F3,F4}; T3 splits {F1}/{F2,F3,F4};
  // T4 sees all four (cannot split); T5, T6 together tell all four apart.
  auto model = model_from_rows({"111111", "110101", "100110", "100100"});
  for (std::size_t t = 1; t < 6; ++t) model.tests[t].active = true;
  auto proc = [](std::string id, std::vector<std::size_t> enables, double cost) {
    fml::Procedure p;
    p.id = std::move(id);
    p.enables = std::move(enables);
    p.cost = cost;
    return p;
  };
  model.refinements.push_back({{0, 1, 2, 3},
                               {proc("halves", {1}, 1), proc("one", {2}, 1), proc("none", {3}, 1),
                                proc("all", {4, 5}, 4)}});
  const Diagnosis d = diagnose(model, input_of({F}));
  ASSERT_EQ(d.groups.size(), 1u);
  const auto& procs = d.groups[0].procedures;
  ASSERT_EQ(procs.size(), 3u);
  EXPECT_EQ(procs[0].procedure.procedure, 0u);  // 1 bit / 1
  EXPECT_NEAR(procs[0].score, 1.0, 1e-12);
  EXPECT_EQ(procs[1].procedure.procedure, 1u);  // H(1/4,3/4) − 3/4·log2 3 = 0.811 bits
  EXPECT_NEAR(procs[1].information_gain_bits, 2 - 0.75 * std::log2(3.0), 1e-12);
  EXPECT_EQ(procs[2].procedure.procedure, 3u);  // 2 bits / 4
  EXPECT_NEAR(procs[2].score, 0.5, 1e-12);
}

TEST(Reasoner, PriorsWeighTheGroupEntropyAndRankTheDiagnoses) {
  auto model = model_from_rows({"10", "10", "01"});
  model.faults[0].prior = 0.001;
  model.faults[1].prior = 0.1;
  model.faults[2].prior = 0.2;
  const Diagnosis d = diagnose(model, input_of({F, U}));
  EXPECT_THAT(diagnosis_sets(d), ElementsAre(ElementsAre(1), ElementsAre(0)));
  EXPECT_NEAR(d.diagnoses[0].probability + d.diagnoses[1].probability, 1.0, 1e-12);
  const double q = 0.001 / 0.101;
  EXPECT_NEAR(d.groups[0].entropy_bits, -q * std::log2(q) - (1 - q) * std::log2(1 - q), 1e-12);
}

TEST(Reasoner, LatchedFailStaysUntilCleared) {
  auto model = model_from_rows({"1"});
  model.tests[0].latching = true;
  Reasoner r(model);
  r.set_result(0, {F, 1});
  r.set_result(0, {P, 2});
  EXPECT_TRUE(r.latched(0));
  EXPECT_TRUE(r.labels().bad.test(0));
  r.clear_latch(0);
  EXPECT_TRUE(r.labels().good.test(0));
}

TEST(Reasoner, ActiveTestFailOutsideItsProcedureDoesNotLatch) {
  auto model = model_with_procedure();
  model.tests[1].latching = true;
  Reasoner r(model);
  r.set_result(1, {F, 1});
  EXPECT_FALSE(r.latched(1));
  r.set_active_procedures({{0, 0}});
  EXPECT_TRUE(r.labels().bad.test(0));  // the raw FAIL counts now the procedure runs
  r.set_result(1, {P, 2});
  EXPECT_FALSE(r.latched(1));
  EXPECT_TRUE(r.labels().good.test(0));
}

TEST(Reasoner, NodeBudgetCutsTheEnumerationAndSaysSo) {
  // Three disjoint pairs: 8 minimal diagnoses of size 3.
  const auto model = model_from_rows({"100", "100", "010", "010", "001", "001"});
  DiagnosisLimits tiny;
  tiny.node_budget = 3;
  const Diagnosis cut = diagnose(model, input_of({F, F, F}), tiny);
  EXPECT_EQ(cut.diagnoses_status, EnumerationStatus::budget_exhausted);
  for (const auto& h : cut.faults) EXPECT_FALSE(h.redundant);
  const Diagnosis full = diagnose(model, input_of({F, F, F}));
  EXPECT_EQ(full.diagnoses_status, EnumerationStatus::complete);
  EXPECT_EQ(full.diagnoses.size(), 8u);
  DiagnosisLimits few;
  few.max_diagnoses = 5;
  const Diagnosis capped = diagnose(model, input_of({F, F, F}), few);
  EXPECT_EQ(capped.diagnoses.size(), 5u);
  EXPECT_EQ(capped.diagnoses_status, EnumerationStatus::budget_exhausted);
  DiagnosisLimits small;
  small.max_cardinality = 2;
  const Diagnosis none = diagnose(model, input_of({F, F, F}), small);
  EXPECT_THAT(none.diagnoses, IsEmpty());
  EXPECT_EQ(none.diagnoses_status, EnumerationStatus::complete);
}

TEST(Reasoner, CheckInputRejectsBadModesAndProcedures) {
  const auto model = model_with_procedure();
  DiagnosisInput in = input_of({F});
  EXPECT_TRUE(check_input(model, in).has_value());
  in.mode = 3;
  EXPECT_EQ(check_input(model, in).error().kind, core::ErrorKind::usage);
  in.mode = 0;
  in.active_procedures = {{0, 7}};
  EXPECT_EQ(check_input(model, in).error().kind, core::ErrorKind::usage);
}

// ---- properties against independent oracles --------------------------------------------------

struct Case {
  std::vector<std::string> rows;  // per fault, over tests
  std::vector<TestResult> results;
  std::vector<double> priors;
};

rc::Gen<Case> gen_case(int max_faults, int max_tests) {
  return rc::gen::exec([=] {
    const int nf = *rc::gen::inRange(1, max_faults + 1);
    const int nt = *rc::gen::inRange(1, max_tests + 1);
    const int density_pct = *rc::gen::inRange(10, 70);
    Case c;
    for (int f = 0; f < nf; ++f) {
      std::string row;
      for (int t = 0; t < nt; ++t) row += *rc::gen::inRange(0, 100) < density_pct ? '1' : '0';
      c.rows.push_back(row);
      c.priors.push_back(*rc::gen::inRange(1, 500) / 1000.0);
    }
    for (int t = 0; t < nt; ++t)
      c.results.push_back(*rc::gen::element(TestResult::pass, TestResult::fail, TestResult::fail,
                                            TestResult::unknown));
    return c;
  });
}

// Like gen_case, but the cells, priors and results come from one generated seed: thousands of
// cells drawn one by one from RapidCheck would dominate the run under ASan.
rc::Gen<Case> gen_large_case(int max_faults, int max_tests) {
  return rc::gen::exec([=] {
    const int nf = *rc::gen::inRange(1, max_faults + 1);
    const int nt = *rc::gen::inRange(1, max_tests + 1);
    const int density_pct = *rc::gen::inRange(1, 70);
    std::mt19937 rng(*rc::gen::arbitrary<std::uint32_t>());
    Case c;
    for (int f = 0; f < nf; ++f) {
      std::string row;
      for (int t = 0; t < nt; ++t) row += static_cast<int>(rng() % 100) < density_pct ? '1' : '0';
      c.rows.push_back(row);
      c.priors.push_back(static_cast<double>(1 + rng() % 499) / 1000.0);
    }
    for (int t = 0; t < nt; ++t)
      c.results.push_back(std::array{TestResult::pass, TestResult::fail, TestResult::fail,
                                     TestResult::unknown}[rng() % 4]);
    return c;
  });
}

fml::CompiledModel model_of(const Case& c) {
  auto m = model_from_rows(c.rows);
  for (std::size_t f = 0; f < m.faults.size(); ++f) m.faults[f].prior = c.priors[f];
  return m;
}

// The closed-form rule written out with std::set, independently of the bitset code.
std::vector<Label> naive_labels(const Case& c) {
  const std::size_t nf = c.rows.size(), nt = c.results.size();
  auto cover = [&](std::size_t t) {
    std::set<std::size_t> s;
    for (std::size_t f = 0; f < nf; ++f)
      if (c.rows[f][t] == '1') s.insert(f);
    return s;
  };
  std::set<std::size_t> good, bad, conflict_union;
  for (std::size_t t = 0; t < nt; ++t)
    if (c.results[t] == TestResult::pass)
      for (std::size_t f : cover(t)) good.insert(f);
  for (std::size_t t = 0; t < nt; ++t) {
    if (c.results[t] != TestResult::fail) continue;
    std::set<std::size_t> residual;
    for (std::size_t f : cover(t))
      if (!good.count(f)) residual.insert(f);
    if (residual.size() == 1) bad.insert(*residual.begin());
    conflict_union.insert(residual.begin(), residual.end());
  }
  std::vector<Label> out;
  for (std::size_t f = 0; f < nf; ++f)
    out.push_back(bad.count(f)              ? Label::bad
                  : conflict_union.count(f) ? Label::suspect
                  : good.count(f)           ? Label::good
                                            : Label::unknown);
  return out;
}

// A fault set explains the observations if no passed test sees any of its faults and every
// failed test that something not exonerated could explain sees one of them.
bool consistent(const Case& c, std::uint32_t set) {
  for (std::size_t t = 0; t < c.results.size(); ++t) {
    bool sees = false, explainable = false;
    for (std::size_t f = 0; f < c.rows.size(); ++f) {
      if (c.rows[f][t] != '1') continue;
      if ((set >> f) & 1U) sees = true;
      bool exonerated = false;
      for (std::size_t u = 0; u < c.results.size(); ++u)
        if (c.results[u] == TestResult::pass && c.rows[f][u] == '1') exonerated = true;
      if (!exonerated) explainable = true;
    }
    if (c.results[t] == TestResult::pass && sees) return false;
    if (c.results[t] == TestResult::fail && explainable && !sees) return false;
  }
  return true;
}

struct Brute {
  std::vector<bool> single_fault;
  std::vector<std::vector<std::size_t>> minimal;  // ranked like the reasoner promises
  bool anything_failed_explainable = false;
};

Brute brute_force(const Case& c, std::size_t max_cardinality) {
  const std::size_t nf = c.rows.size();
  Brute b;
  bool any_fail = false;
  for (TestResult r : c.results) any_fail = any_fail || r == TestResult::fail;
  for (std::size_t f = 0; f < nf; ++f) {
    // {f} alone: sees every failed test (explainable or not) and no passed one.
    bool ok = any_fail;
    for (std::size_t t = 0; t < c.results.size(); ++t) {
      if (c.results[t] == TestResult::fail && c.rows[f][t] != '1') ok = false;
      if (c.results[t] == TestResult::pass && c.rows[f][t] == '1') ok = false;
    }
    b.single_fault.push_back(ok);
  }
  std::vector<std::uint32_t> consistent_sets;
  for (std::uint32_t s = 0; s < (1U << nf); ++s)
    if (consistent(c, s)) consistent_sets.push_back(s);
  // The empty set is consistent exactly when nothing explainable failed: then nothing is listed.
  if (std::find(consistent_sets.begin(), consistent_sets.end(), 0U) != consistent_sets.end())
    return b;
  b.anything_failed_explainable = true;
  std::vector<std::pair<double, std::vector<std::size_t>>> ranked;
  for (std::uint32_t s : consistent_sets) {
    bool minimal = true;
    for (std::uint32_t o : consistent_sets)
      if (o != s && (o & s) == o) minimal = false;
    if (!minimal || static_cast<std::size_t>(std::popcount(s)) > max_cardinality) continue;
    std::vector<std::size_t> faults;
    double score = 0;
    for (std::size_t f = 0; f < nf; ++f)
      if ((s >> f) & 1U) {
        faults.push_back(f);
        score += std::log(c.priors[f] / (1 - c.priors[f]));
      }
    ranked.emplace_back(score, faults);
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& x, const auto& y) {
    if (x.first != y.first) return x.first > y.first;
    if (x.second.size() != y.second.size()) return x.second.size() < y.second.size();
    return x.second < y.second;
  });
  for (auto& [score, faults] : ranked) b.minimal.push_back(faults);
  return b;
}

RC_GTEST_PROP(ReasonerProperty, LabelsEqualTheNaiveClosedFormRule, ()) {
  const Case c = *gen_case(10, 10);
  const Diagnosis d = diagnose(model_of(c), input_of(c.results));
  RC_ASSERT(labels_of(d) == naive_labels(c));
}

// Wide and tall matrices: 1, 2 and more words per row (the fixed-size and the generic label
// kernels) and more than 64 tests (several result-mask chunks, SIMD body and scalar tail).
RC_GTEST_PROP(ReasonerProperty, LabelsEqualTheNaiveRuleOnLargeMatrices, ()) {
  const Case c = *gen_large_case(200, 140);  // up to 4 words per row, 3 mask chunks
  const LabelSets l = compute_labels(model_of(c).matrices[0], c.rows.size(), c.results);
  const std::vector<Label> want = naive_labels(c);
  for (std::size_t f = 0; f < c.rows.size(); ++f) {
    const Label got = l.bad.test(f)       ? Label::bad
                      : l.suspect.test(f) ? Label::suspect
                      : l.good.test(f)    ? Label::good
                                          : Label::unknown;
    RC_ASSERT(got == want[f]);
    RC_ASSERT(l.unknown.test(f) == (want[f] == Label::unknown));
  }
  RC_ASSERT(l.unknown.count() ==
            static_cast<std::size_t>(std::count(want.begin(), want.end(), Label::unknown)));
}

// The Diagnoser (buffers reused between calls, flat matrix copy) gives exactly the value API's
// labels and groups, call after call with changing results and a mode switch.
RC_GTEST_PROP(ReasonerProperty, DiagnoserEqualsTheValueFunctionsAcrossCalls, ()) {
  const Case c = *gen_large_case(200, 140);
  // The second mode's matrix and the results of each call from one generated seed (thousands
  // of cells: drawing each from RapidCheck would dominate the run under ASan).
  std::mt19937 rng(*rc::gen::arbitrary<std::uint32_t>());
  auto model = model_from_rows(c.rows, 2);
  for (auto& cover : model.matrices[1].cover)
    for (std::size_t f = 0; f < c.rows.size(); ++f) cover.set(f, rng() % 4 == 0);
  for (std::size_t f = 0; f < model.faults.size(); ++f) model.faults[f].prior = c.priors[f];
  Diagnoser d(model);
  const int calls = *rc::gen::inRange(1, 5);
  for (int k = 0; k < calls; ++k) {
    const std::size_t mode = rng() % 2;
    std::vector<TestResult> effective;
    for (std::size_t t = 0; t < c.results.size(); ++t)
      effective.push_back(k == 0 ? c.results[t]
                                 : std::array{TestResult::pass, TestResult::fail, TestResult::fail,
                                              TestResult::unknown}[rng() % 4]);
    d.run(mode, effective);
    const LabelSets want = compute_labels(model.matrices[mode], c.rows.size(), effective);
    RC_ASSERT(d.labels() == want);
    const auto groups = ambiguity_groups(model, mode, want, effective);
    RC_ASSERT(d.groups().to_values() == groups);
    std::vector<std::size_t> failed;
    for (std::size_t t = 0; t < effective.size(); ++t)
      if (effective[t] == TestResult::fail) failed.push_back(t);
    RC_ASSERT(std::vector<std::size_t>(d.failed_tests().begin(), d.failed_tests().end()) == failed);
  }
}

// The naive rule's labels, single-fault candidates and groups of one mode's matrix, written out
// with std::set / std::map from the cells (independent of every bitset kernel).
struct NaiveDiagnosis {
  std::vector<Label> labels;
  std::vector<bool> single_fault;
  std::vector<std::vector<std::size_t>> groups;  // ordered by first fault
};

NaiveDiagnosis naive_diagnosis(const fml::CompiledModel& model, std::size_t mode,
                               const std::vector<TestResult>& results) {
  Case c;
  c.results = results;
  for (std::size_t f = 0; f < model.faults.size(); ++f) {
    std::string row;
    for (std::size_t t = 0; t < results.size(); ++t)
      row += model.matrices[mode].cover[t].test(f) ? '1' : '0';
    c.rows.push_back(row);
  }
  NaiveDiagnosis n;
  n.labels = naive_labels(c);
  const bool any_fail = std::count(results.begin(), results.end(), TestResult::fail) > 0;
  std::map<std::string, std::vector<std::size_t>> by_known_row;
  for (std::size_t f = 0; f < c.rows.size(); ++f) {
    bool sf = any_fail && n.labels[f] != Label::good;
    std::string known_row;
    for (std::size_t t = 0; t < results.size(); ++t) {
      if (results[t] == TestResult::fail && c.rows[f][t] != '1') sf = false;
      if (results[t] != TestResult::unknown) known_row += c.rows[f][t];
    }
    n.single_fault.push_back(sf);
    if (n.labels[f] == Label::suspect) by_known_row[known_row].push_back(f);
  }
  for (auto& [row, faults] : by_known_row) n.groups.push_back(faults);
  std::sort(n.groups.begin(), n.groups.end());
  return n;
}

// The small-model kernel (≤ 128 faults: GOOD from the 4-row union table; with ≤ 128 tests too,
// labels test-major or fault-major and groups from hashed column signatures into a flat
// partition), in its AVX2 build (where the CPU has one) and its portable build, equals the
// generic word loops and the naive rule, on
// 1–130 faults (one word, two words, and just past the kernel's limit) and 1–140 tests, call
// after call with changing results — from all-fail (many suspects, the AOS hard case) to mostly
// passed — and a mode switch to a matrix with duplicated fault columns (large groups, colliding
// signatures).
RC_GTEST_PROP(ReasonerProperty, SmallModelKernelEqualsTheGenericPathAndTheNaiveRule, ()) {
  const Case c = *gen_large_case(130, 140);
  const std::size_t faults = c.rows.size(), tests = c.results.size();
  std::mt19937 rng(*rc::gen::arbitrary<std::uint32_t>());
  auto model = model_from_rows(c.rows, 2);
  for (std::size_t f = 0; f < faults; ++f) {
    model.faults[f].prior = c.priors[f];
    const std::size_t twin = rng() % 3 == 0 ? rng() % (f + 1) : f;  // f's column in mode 1
    for (std::size_t t = 0; t < tests; ++t)
      model.matrices[1].cover[t].set(
          f, twin == f ? rng() % 5 == 0 : model.matrices[1].cover[t].test(twin));
  }
  Diagnoser fast(model);  // the AVX2 build where the CPU has it
  Diagnoser portable(model, Diagnoser::Kernel::portable);
  Diagnoser generic(model, Diagnoser::Kernel::generic);
  RC_ASSERT(fast.small_labels() == (faults <= 128));
  RC_ASSERT(fast.small_groups() == (faults <= 128 && tests <= 128));
  RC_ASSERT(portable.small_groups() == fast.small_groups() && !portable.avx2());
  RC_ASSERT(!fast.avx2() || fast.small_groups());
  RC_ASSERT(!generic.small_labels() && !generic.small_groups() && !generic.avx2());
  const int calls = *rc::gen::inRange(1, 6);
  for (int k = 0; k < calls; ++k) {
    const std::size_t mode = rng() % 2;
    const unsigned pass_pct = std::array{0U, 10U, 50U, 90U}[rng() % 4];
    std::vector<TestResult> effective;
    for (std::size_t t = 0; t < tests; ++t) {
      const unsigned x = rng() % 100;
      effective.push_back(k == 0         ? c.results[t]
                          : x < pass_pct ? TestResult::pass
                          : x % 4 == 0   ? TestResult::unknown
                                         : TestResult::fail);
    }
    fast.run(mode, effective);
    portable.run(mode, effective);
    generic.run(mode, effective);
    const std::vector<std::size_t> generic_failed(generic.failed_tests().begin(),
                                                  generic.failed_tests().end());
    for (const Diagnoser* d : {&fast, &portable}) {
      RC_ASSERT(d->labels() == generic.labels());
      RC_ASSERT(d->groups().to_values() == generic.groups().to_values());
      RC_ASSERT(std::vector<std::size_t>(d->failed_tests().begin(), d->failed_tests().end()) ==
                generic_failed);
    }
    const NaiveDiagnosis want = naive_diagnosis(model, mode, effective);
    const LabelSets& l = fast.labels();
    for (std::size_t f = 0; f < faults; ++f) {
      const Label got = l.bad.test(f)       ? Label::bad
                        : l.suspect.test(f) ? Label::suspect
                        : l.good.test(f)    ? Label::good
                                            : Label::unknown;
      RC_ASSERT(got == want.labels[f]);
      RC_ASSERT(l.unknown.test(f) == (want.labels[f] == Label::unknown));
      RC_ASSERT(l.single_fault.test(f) == want.single_fault[f]);
    }
    std::vector<std::vector<std::size_t>> got_groups;
    for (const GroupsView::Group g : fast.groups())
      got_groups.emplace_back(g.faults.begin(), g.faults.end());
    RC_ASSERT(got_groups == want.groups);
  }
}

RC_GTEST_PROP(ReasonerProperty, CandidatesAndMinimalDiagnosesEqualBruteForce, ()) {
  const Case c = *gen_case(8, 8);
  const std::size_t cap = *rc::gen::inRange<std::size_t>(1, 9);
  DiagnosisLimits limits;
  limits.max_cardinality = cap;
  limits.max_diagnoses = 1000;
  limits.node_budget = 1'000'000;
  const Diagnosis d = diagnose(model_of(c), input_of(c.results), limits);
  const Brute b = brute_force(c, cap);
  for (std::size_t f = 0; f < c.rows.size(); ++f)
    RC_ASSERT(d.faults[f].single_fault_candidate == b.single_fault[f]);
  RC_ASSERT(d.diagnoses_status == EnumerationStatus::complete);
  RC_ASSERT(diagnosis_sets(d) == b.minimal);
  for (std::size_t f = 0; f < c.rows.size(); ++f) {
    bool in_any = false;
    for (const auto& m : b.minimal) in_any = in_any || std::count(m.begin(), m.end(), f);
    RC_ASSERT(d.faults[f].in_minimal_diagnosis == in_any);
    RC_ASSERT(d.faults[f].redundant == (d.faults[f].label == Label::suspect && !in_any));
  }
}

RC_GTEST_PROP(ReasonerProperty, CutEnumerationListsOnlyTrueMinimalDiagnoses, ()) {
  const Case c = *gen_case(8, 8);
  DiagnosisLimits limits;
  limits.node_budget = *rc::gen::inRange<std::size_t>(0, 20);
  limits.max_diagnoses = *rc::gen::inRange<std::size_t>(1, 4);
  const Diagnosis d = diagnose(model_of(c), input_of(c.results), limits);
  const Brute b = brute_force(c, limits.max_cardinality);
  RC_ASSERT(d.diagnoses.size() <= limits.max_diagnoses);
  for (const auto& x : d.diagnoses)
    RC_ASSERT(std::find(b.minimal.begin(), b.minimal.end(), x.faults) != b.minimal.end());
  if (d.diagnoses_status == EnumerationStatus::complete) RC_ASSERT(diagnosis_sets(d) == b.minimal);
}

// Conflicts in independent parts (disjoint fault ranges, shuffled together): splitting into
// connected parts lists exactly the diagnoses of the single search, ranked the same, whenever
// both are complete; under tight limits it lists only true minimal diagnoses.
RC_GTEST_PROP(ReasonerProperty, SplitIntoConnectedPartsEqualsTheSingleSearch, ()) {
  const std::size_t parts = *rc::gen::inRange<std::size_t>(1, 5);
  const std::size_t width = *rc::gen::inRange<std::size_t>(1, 6);  // faults per part
  const std::size_t faults = parts * width + 2;                    // two faults in no conflict
  std::vector<core::Bitset> conflicts;
  for (std::size_t p = 0; p < parts; ++p) {
    const int count = *rc::gen::inRange(1, 5);
    for (int c = 0; c < count; ++c) {
      core::Bitset conflict(faults);
      for (std::size_t f = 0; f < width; ++f)
        if (*rc::gen::inRange(0, 2)) conflict.set(p * width + f);
      conflicts.push_back(conflict);
    }
  }
  std::mt19937 rng(*rc::gen::arbitrary<std::uint32_t>());
  std::shuffle(conflicts.begin(), conflicts.end(), rng);
  std::vector<double> priors;
  for (std::size_t f = 0; f < faults; ++f) priors.push_back(*rc::gen::inRange(1, 500) / 1000.0);
  DiagnosisLimits wide;
  wide.max_cardinality = *rc::gen::inRange<std::size_t>(1, 8);
  wide.max_diagnoses = 100'000;
  wide.node_budget = 10'000'000;
  const DiagnosesResult split = minimal_hitting_sets(conflicts, priors, wide, true);
  const DiagnosesResult single = minimal_hitting_sets(conflicts, priors, wide, false);
  RC_ASSERT(single.status == EnumerationStatus::complete);
  RC_ASSERT(split.status == EnumerationStatus::complete);
  RC_ASSERT(split.diagnoses == single.diagnoses);

  DiagnosisLimits tight;
  tight.max_cardinality = wide.max_cardinality;
  tight.max_diagnoses = *rc::gen::inRange<std::size_t>(1, 6);
  tight.node_budget = *rc::gen::inRange<std::size_t>(0, 40);
  const DiagnosesResult cut = minimal_hitting_sets(conflicts, priors, tight, true);
  RC_ASSERT(cut.diagnoses.size() <= tight.max_diagnoses);
  for (const auto& d : cut.diagnoses) {
    bool listed = false;
    for (const auto& w : single.diagnoses) listed = listed || w.faults == d.faults;
    RC_ASSERT(listed);
  }
  if (cut.status == EnumerationStatus::complete) {
    RC_ASSERT(cut.diagnoses.size() == single.diagnoses.size());
    for (std::size_t i = 0; i < cut.diagnoses.size(); ++i)
      RC_ASSERT(cut.diagnoses[i].faults == single.diagnoses[i].faults);
  }
}

RC_GTEST_PROP(ReasonerProperty, GroupsPartitionSuspectsByTheirKnownRow, ()) {
  const Case c = *gen_case(10, 10);
  const Diagnosis d = diagnose(model_of(c), input_of(c.results));
  auto known_row = [&](std::size_t f) {
    std::string row;
    for (std::size_t t = 0; t < c.results.size(); ++t)
      if (c.results[t] != TestResult::unknown) row += c.rows[f][t];
    return row;
  };
  std::map<std::string, std::vector<std::size_t>> expected;
  for (std::size_t f = 0; f < c.rows.size(); ++f)
    if (d.faults[f].label == Label::suspect) expected[known_row(f)].push_back(f);
  std::vector<std::vector<std::size_t>> want;
  for (auto& [row, faults] : expected) want.push_back(faults);
  std::sort(want.begin(), want.end());
  std::vector<std::vector<std::size_t>> got;
  for (const auto& g : d.groups) got.push_back(g.faults);
  RC_ASSERT(got == want);
}

RC_GTEST_PROP(ReasonerProperty, PermutingTestsAndFaultsChangesNothing, ()) {
  const Case c = *gen_case(10, 10);
  const std::size_t nf = c.rows.size(), nt = c.results.size();
  std::vector<std::size_t> pf(nf), pt(nt);
  std::iota(pf.begin(), pf.end(), 0);
  std::iota(pt.begin(), pt.end(), 0);
  auto shuffle = [](std::vector<std::size_t>& v) {
    for (std::size_t i = v.size(); i > 1; --i)
      std::swap(v[i - 1], v[*rc::gen::inRange<std::size_t>(0, i)]);
  };
  shuffle(pf);
  shuffle(pt);
  // Fault f of the original is fault pf[f] of the permuted case; test t is pt[t].
  Case p = c;
  for (std::size_t f = 0; f < nf; ++f) {
    p.priors[pf[f]] = c.priors[f];
    for (std::size_t t = 0; t < nt; ++t) p.rows[pf[f]][pt[t]] = c.rows[f][t];
  }
  for (std::size_t t = 0; t < nt; ++t) p.results[pt[t]] = c.results[t];
  const Diagnosis a = diagnose(model_of(c), input_of(c.results));
  const Diagnosis b = diagnose(model_of(p), input_of(p.results));
  for (std::size_t f = 0; f < nf; ++f) RC_ASSERT(a.faults[f] == b.faults[pf[f]]);
  std::set<std::vector<std::size_t>> da, db, ga, gb;
  for (const auto& x : a.diagnoses) {
    std::vector<std::size_t> m;
    for (std::size_t f : x.faults) m.push_back(pf[f]);
    std::sort(m.begin(), m.end());
    da.insert(m);
  }
  for (const auto& x : b.diagnoses) db.insert(x.faults);
  RC_ASSERT(da == db);
  for (const auto& g : a.groups) {
    std::vector<std::size_t> m;
    for (std::size_t f : g.faults) m.push_back(pf[f]);
    std::sort(m.begin(), m.end());
    ga.insert(m);
  }
  for (const auto& g : b.groups) gb.insert(g.faults);
  RC_ASSERT(ga == gb);
  std::set<std::size_t> ia, ib;
  for (std::size_t t : a.inconsistent_tests) ia.insert(pt[t]);
  ib.insert(b.inconsistent_tests.begin(), b.inconsistent_tests.end());
  RC_ASSERT(ia == ib);
}

RC_GTEST_PROP(ReasonerProperty, IncrementalUpdatesEqualFullRecomputation, ()) {
  const Case c = *gen_case(70, 12);  // > 64 faults: several words
  auto model = model_from_rows(c.rows, 2);
  const std::size_t nt = c.results.size();
  // Mode 1: a different random matrix and some tests not observable.
  for (std::size_t t = 0; t < nt; ++t) {
    model.matrices[1].observable[t] = *rc::gen::inRange(0, 4) != 0;
    for (std::size_t f = 0; f < c.rows.size(); ++f)
      model.matrices[1].cover[t].set(f, *rc::gen::inRange(0, 5) == 0);
    model.tests[t].latching = *rc::gen::inRange(0, 3) == 0;
    model.tests[t].active = *rc::gen::inRange(0, 3) == 0;
  }
  fml::Procedure proc;
  proc.id = "p";
  for (std::size_t t = 0; t < nt; ++t)
    if (model.tests[t].active && *rc::gen::inRange(0, 2)) proc.enables.push_back(t);
  model.refinements.push_back({{}, {proc}});

  Reasoner r(model);
  // The oracle's own state: raw results, latches, mode, running procedure.
  std::vector<TestResult> raw(nt, TestResult::unknown);
  std::vector<bool> latched(nt, false);
  std::size_t mode = 0;
  bool running = false;
  auto counts = [&](std::size_t t) {
    return model.matrices[mode].observable[t] &&
           (!model.tests[t].active ||
            (running && std::count(proc.enables.begin(), proc.enables.end(), t)));
  };
  const int steps = *rc::gen::inRange(1, 40);
  for (int s = 0; s < steps; ++s) {
    const int op = *rc::gen::inRange(0, 10);
    if (op < 7) {
      const std::size_t t = *rc::gen::inRange<std::size_t>(0, nt);
      const TestResult v =
          *rc::gen::element(TestResult::pass, TestResult::fail, TestResult::unknown);
      raw[t] = v;
      if (model.tests[t].latching && v == TestResult::fail && counts(t)) latched[t] = true;
      r.set_result(t, {v, static_cast<double>(s)});
    } else if (op == 7) {
      const std::size_t t = *rc::gen::inRange<std::size_t>(0, nt);
      latched[t] = false;
      r.clear_latch(t);
    } else if (op == 8) {
      running = !running;
      r.set_active_procedures(running ? std::vector<ProcedureRef>{{0, 0}}
                                      : std::vector<ProcedureRef>{});
    } else {
      mode = 1 - mode;
      r.set_mode(mode);
    }
    std::vector<TestResult> effective(nt, TestResult::unknown);
    for (std::size_t t = 0; t < nt; ++t)
      if (counts(t)) effective[t] = latched[t] ? TestResult::fail : raw[t];
    RC_ASSERT(r.effective_results() == effective);
    RC_ASSERT(r.labels() == compute_labels(model.matrices[mode], c.rows.size(), effective));
  }
}

}  // namespace
}  // namespace haven::diagnosis
