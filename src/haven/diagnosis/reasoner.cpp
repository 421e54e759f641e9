#include "haven/diagnosis/reasoner.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>
#include <numeric>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// A second build of the small-model kernel for AVX2 + BMI + POPCNT, chosen at run time.
#if defined(__x86_64__) && defined(__GNUC__)
#define HAVEN_DIAGNOSIS_X86_DISPATCH 1
#include <immintrin.h>
#else
#define HAVEN_DIAGNOSIS_X86_DISPATCH 0
#endif

#include <fmt/format.h>

namespace haven::diagnosis {

namespace {

using core::Bitset;

std::vector<bool> enabled_tests(const fml::CompiledModel& model,
                                std::span<const ProcedureRef> active) {
  std::vector<bool> enabled(model.tests.size(), false);
  for (const ProcedureRef& ref : active) {
    const fml::Procedure& procedure = model.refinements[ref.refinement].procedures[ref.procedure];
    for (std::size_t t : procedure.enables) enabled[t] = true;
  }
  return enabled;
}

TestResult effective_result(const fml::CompiledModel& model, const fml::ModeMatrix& matrix,
                            const std::vector<bool>& enabled, std::size_t test, TestResult raw) {
  if (!matrix.observable[test]) return TestResult::unknown;
  if (model.tests[test].active && !enabled[test]) return TestResult::unknown;
  return raw;
}

// `b` becomes the empty set over n elements, keeping its storage when the size matches.
void reset_to(Bitset& b, std::size_t n) {
  if (b.size() != n)
    b = Bitset(n);
  else
    b.clear();
}

// BAD, SUSPECT, UNKNOWN, SF and the inconsistent tests from GOOD and the failed tests, into the
// storage `labels` already has (one pass over the failed tests' words, one over all words).
// kWords > 0: the row length fixed at compile time (small models), the sets kept in registers.
template <std::size_t kWords, class Rows>
void derive_from_failed(const Rows& rows, std::span<const std::size_t> failed, LabelSets& labels) {
  const std::size_t fault_count = labels.good.size();
  // Every word of these is written at the end; they only need the right size (and zeros in
  // the generic path, which accumulates in place).
  for (Bitset* b : {&labels.bad, &labels.suspect, &labels.single_fault, &labels.unknown}) {
    if (b->size() != fault_count)
      *b = Bitset(fault_count);
    else if constexpr (kWords == 0)
      b->clear();
  }
  labels.inconsistent_tests.clear();
  const std::size_t words = kWords > 0 ? kWords : labels.good.word_count();
  assert(words == labels.good.word_count());
  const std::size_t tail = fault_count % Bitset::kWordBits;
  const Bitset::Word tail_mask = tail != 0 ? (Bitset::Word{1} << tail) - 1 : ~Bitset::Word{0};
  // Local copies when the size is fixed (no aliasing with the rows), else the sets themselves.
  constexpr std::size_t kLocal = kWords > 0 ? kWords : 1;
  Bitset::Word good_l[kLocal], bad_l[kLocal] = {}, cu_l[kLocal] = {}, sf_l[kLocal];
  const Bitset::Word* good = kWords > 0 ? good_l : labels.good.words();
  Bitset::Word* bad = kWords > 0 ? bad_l : labels.bad.words();
  Bitset::Word* conflict_union = kWords > 0 ? cu_l : labels.suspect.words();
  Bitset::Word* sf = kWords > 0 ? sf_l : labels.single_fault.words();
  if constexpr (kWords > 0) std::copy_n(labels.good.words(), kWords, good_l);
  // SF starts as "everything" and is ANDed with each failed cover, which trims it.
  std::fill(sf, sf + words, failed.empty() ? Bitset::Word{0} : ~Bitset::Word{0});
  for (std::size_t t : failed) {
    const Bitset::Word* cover = rows(t);
    // |C_t| ∈ {0, 1, more}: the number of non-zero words and whether the last one has one bit
    // (no popcount: the portable build has no popcnt instruction).
    std::size_t nonzero_words = 0;
    std::size_t last_word = 0;
    bool one_bit = false;
    for (std::size_t w = 0; w < words; ++w) {
      const Bitset::Word c = cover[w] & ~good[w];
      sf[w] &= cover[w];
      conflict_union[w] |= c;
      if (c) {
        ++nonzero_words;
        last_word = w;
        one_bit = (c & (c - 1)) == 0;
      }
    }
    if (nonzero_words == 0) [[unlikely]]
      labels.inconsistent_tests.push_back(t);
    if (nonzero_words == 1 && one_bit) bad[last_word] |= cover[last_word] & ~good[last_word];
  }
  Bitset::Word* out_bad = labels.bad.words();
  Bitset::Word* out_suspect = labels.suspect.words();
  Bitset::Word* out_sf = labels.single_fault.words();
  Bitset::Word* out_unknown = labels.unknown.words();
  for (std::size_t w = 0; w < words; ++w) {
    const Bitset::Word g = good[w], b = bad[w], cu = conflict_union[w];
    out_sf[w] = sf[w] & ~g;
    // BAD ⊆ ∪ C_t, so UNKNOWN = ¬(GOOD ∪ ∪ C_t); bits past the size stay zero.
    out_unknown[w] = ~(g | cu) & (w + 1 == words ? tail_mask : ~Bitset::Word{0});
    out_suspect[w] = cu & ~b;
    out_bad[w] = b;
  }
}

template <class Rows>
void derive_any(const Rows& rows, std::span<const std::size_t> failed, LabelSets& labels) {
  switch (labels.good.word_count()) {
    case 1: derive_from_failed<1>(rows, failed, labels); break;
    case 2: derive_from_failed<2>(rows, failed, labels); break;
    default: derive_from_failed<0>(rows, failed, labels); break;
  }
}

// D-matrix rows as word pointers: the model's bitsets, or one flat array (row t at t·words).
struct CoverRows {
  const fml::ModeMatrix* matrix;
  const Bitset::Word* operator()(std::size_t t) const { return matrix->cover[t].words(); }
};
struct FlatRows {
  const Bitset::Word* base;
  std::size_t words;
  const Bitset::Word* operator()(std::size_t t) const { return base + t * words; }
};

// Bit i of `pass` / `fail`: results[i] is PASS / FAIL (len ≤ 64). SSE2 compares 16 results at
// once where available; the scalar loop is the reference and the tail.
[[gnu::always_inline]] inline void result_masks(const TestResult* results, std::size_t len,
                                                std::uint64_t& pass, std::uint64_t& fail) {
  pass = 0;
  fail = 0;
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128i p = _mm_set1_epi8(static_cast<char>(TestResult::pass));
  const __m128i f = _mm_set1_epi8(static_cast<char>(TestResult::fail));
  for (; i + 16 <= len; i += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(results + i));
    pass |= std::uint64_t{static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, p)))} << i;
    fail |= std::uint64_t{static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, f)))} << i;
  }
#endif
  for (; i < len; ++i) {
    pass |= std::uint64_t{results[i] == TestResult::pass} << i;
    fail |= std::uint64_t{results[i] == TestResult::fail} << i;
  }
}

// GOOD := ∪ rows of the passed tests (only those rows are read); failed[0, returned count) gets
// the failed tests, ascending (room for effective.size()). kWords > 0 fixes the row length at
// compile time (small models).
template <std::size_t kWords, class Rows>
std::size_t or_passed_rows(const Rows& rows, std::span<const TestResult> effective,
                           std::size_t words, Bitset::Word* good, std::size_t* failed) {
  const std::size_t n = effective.size();
  std::size_t failed_count = 0;
  if constexpr (kWords > 0) std::fill_n(good, kWords, Bitset::Word{0});
  for (std::size_t base = 0; base < n; base += 64) {
    std::uint64_t pass = 0, fail = 0;
    result_masks(effective.data() + base, std::min<std::size_t>(64, n - base), pass, fail);
    if constexpr (kWords > 0) {
      Bitset::Word acc[kWords];  // in registers: no store per row
      std::copy_n(good, kWords, acc);
      while (pass) {
        const Bitset::Word* row = rows(base + static_cast<std::size_t>(std::countr_zero(pass)));
        for (std::size_t w = 0; w < kWords; ++w) acc[w] |= row[w];
        pass &= pass - 1;
      }
      std::copy_n(acc, kWords, good);
    } else {
      while (pass) {
        const Bitset::Word* row = rows(base + static_cast<std::size_t>(std::countr_zero(pass)));
        for (std::size_t w = 0; w < words; ++w) good[w] |= row[w];
        pass &= pass - 1;
      }
    }
    while (fail) {
      failed[failed_count++] = base + static_cast<std::size_t>(std::countr_zero(fail));
      fail &= fail - 1;
    }
  }
  return failed_count;
}

// Labels from effective results; failed[0, returned count) = the failed tests (room for
// effective.size()).
template <class Rows>
std::size_t labels_from_rows(const Rows& rows, std::size_t fault_count,
                             std::span<const TestResult> effective, LabelSets& out,
                             std::size_t* failed) {
  // The fixed-size kernels zero GOOD themselves (no memset call for two words).
  if (out.good.size() != fault_count || out.good.word_count() > 2) reset_to(out.good, fault_count);
  const std::size_t words = out.good.word_count();
  Bitset::Word* good = out.good.words();
  std::size_t n = 0;
  switch (words) {
    case 1: n = or_passed_rows<1>(rows, effective, words, good, failed); break;
    case 2: n = or_passed_rows<2>(rows, effective, words, good, failed); break;
    default: n = or_passed_rows<0>(rows, effective, words, good, failed); break;
  }
  derive_any(rows, std::span<const std::size_t>(failed, n), out);
  return n;
}

// Labels, SF and inconsistent tests of a small model (kWords ∈ {1, 2} words per row), every
// set in locals. GOOD comes from the 4-row union table: for every 4 consecutive tests, the
// union of the rows of those that passed is one table entry, indexed by their 4 PASS bits. The
// lookups are independent of each other — unlike a bit walk over the passed tests, whose
// serial countr_zero / clear-lowest-bit chain costs ~2 cycles per passed test — and there are
// ⌈T/4⌉ of them whatever the number of passes. Then one pass over the failed tests as in
// derive_from_failed, straight from the FAIL bits. failed[0, returned count) gets the failed
// tests, ascending; fail_words[⌈T/64⌉] the FAIL bits (word k: tests 64k..64k+63);
// `inconsistent` is scratch with room for every test.
// Precondition: every set of `out` has the model's size.
template <std::size_t kWords>
std::size_t small_model_labels(const Bitset::Word* table, const Bitset::Word* rows,
                               std::span<const TestResult> effective, LabelSets& out,
                               std::size_t* failed, std::size_t* inconsistent,
                               std::uint64_t* fail_words) {
  static_assert(kWords == 1 || kWords == 2);
  // Every set is two named words (the second constant zero for one word): arrays of locals
  // were spilled to the stack and read back half at a time, stalling store forwarding.
  auto word1 = [](const Bitset::Word* p) { return kWords == 2 ? p[1] : Bitset::Word{0}; };
  const std::size_t n = effective.size();
  Bitset::Word good0 = 0, good1 = 0;
  for (std::size_t base = 0; base < n; base += 64) {
    const std::size_t len = std::min<std::size_t>(64, n - base);
    std::uint64_t pass = 0;
    result_masks(effective.data() + base, len, pass, fail_words[base / 64]);
    // Entry j·16 + m of the chunk, as a byte offset: (m·16 or m·8) with m = the 4 PASS bits.
    const char* chunk = reinterpret_cast<const char*>(table + (base / 4) * 16 * kWords);
    auto lookup = [&](std::size_t j) {
      constexpr std::size_t kEntryBytes = kWords * sizeof(Bitset::Word);
      const std::size_t offset = ((pass >> (4 * j)) & 15) * kEntryBytes;
      const auto* entry =
          reinterpret_cast<const Bitset::Word*>(chunk + j * 16 * kEntryBytes + offset);
      good0 |= entry[0];
      good1 |= word1(entry);
    };
    if (len == 64) {
#pragma GCC unroll 16
      for (std::size_t j = 0; j < 16; ++j) lookup(j);
    } else {
      for (std::size_t j = 0; j < (len + 3) / 4; ++j) lookup(j);
    }
  }
  const Bitset::Word not_good0 = ~good0, not_good1 = ~good1;
  Bitset::Word bad0 = 0, bad1 = 0, union0 = 0, union1 = 0;
  Bitset::Word sf0 = ~Bitset::Word{0}, sf1 = ~Bitset::Word{0};  // trimmed by each failed cover
  std::size_t inconsistent_count = 0, failed_count = 0;
  // The failed tests straight from the FAIL bits (no list written and read back).
  for (std::size_t base = 0; base < n; base += 64)
    for (std::uint64_t fail = fail_words[base / 64]; fail; fail &= fail - 1) {
      const std::size_t t = base + static_cast<std::size_t>(std::countr_zero(fail));
      failed[failed_count++] = t;
      const Bitset::Word* cover = rows + t * kWords;
      const Bitset::Word cover0 = cover[0], cover1 = word1(cover);
      const Bitset::Word c0 = cover0 & not_good0, c1 = cover1 & not_good1;  // C_t
      sf0 &= cover0;
      sf1 &= cover1;
      union0 |= c0;
      union1 |= c1;
      // |C_t| ∈ {0, 1, more}: at most one bit in each word, then which words are non-zero.
      if (((c0 & (c0 - 1)) | (c1 & (c1 - 1))) == 0) {
        if ((c0 | c1) == 0)
          inconsistent[inconsistent_count++] = t;
        else if (c0 == 0 || c1 == 0) {
          bad0 |= c0;
          bad1 |= c1;
        }
      }
    }
  if (failed_count == 0) sf0 = sf1 = 0;
  const std::size_t tail = out.good.size() % Bitset::kWordBits;
  const Bitset::Word last_mask = tail != 0 ? (Bitset::Word{1} << tail) - 1 : ~Bitset::Word{0};
  // BAD ⊆ ∪ C_t, so UNKNOWN = ¬(GOOD ∪ ∪ C_t); bits past the size stay zero.
  auto store = [&](Bitset& set, Bitset::Word w0, Bitset::Word w1) {
    set.words()[0] = w0;
    if constexpr (kWords == 2) set.words()[1] = w1;
  };
  store(out.good, good0, good1);
  store(out.bad, bad0, bad1);
  store(out.suspect, union0 & ~bad0, union1 & ~bad1);
  store(out.single_fault, sf0 & not_good0, sf1 & not_good1);
  store(out.unknown, ~(good0 | union0) & (kWords == 1 ? last_mask : ~Bitset::Word{0}),
        ~(good1 | union1) & last_mask);
  // One copy at the end (capacity reserved: no allocation); a push_back per test was not
  // inlined here and cost a call each.
  out.inconsistent_tests.assign(inconsistent, inconsistent + inconsistent_count);
  return failed_count;
}

// Signature slots of the small-model group kernel: ≤ 128 groups in 512 slots keeps linear
// probing near one probe (1,024 and 2,048 slots measured the same on the hard case).
constexpr std::size_t kSignatureSlots = 512;

// The ambiguity group of a suspect from its signature (small-model kernel): a Fibonacci
// (multiplicative) hash of the two words folded into one, top 9 bits → one of 512 slots.
// Equal signatures are confirmed by comparing both words, so collisions cost time, never
// results.
inline std::size_t signature_slot(std::uint64_t s0, std::uint64_t s1) {
  return static_cast<std::size_t>(((s0 ^ std::rotl(s1, 31)) * 0x9E3779B97F4A7C15ULL) >> 55);
}

// A set of ≤ 128 faults in the small-model kernel: one word, or two in one SSE register (GCC
// vector extension: portable, lowered to word pairs where there is no vector unit).
using U64x2 = std::uint64_t __attribute__((vector_size(16)));
template <std::size_t kWords>
using FaultSet = std::conditional_t<kWords == 1, std::uint64_t, U64x2>;

template <std::size_t kWords>
[[gnu::always_inline]] inline FaultSet<kWords> load_set(const detail::WordPair& p) {
  if constexpr (kWords == 1) {
    return p.word[0];
  } else {
    U64x2 v;  // an aligned load (WordPair is 16-byte aligned), so SSE folds it into the op
    std::memcpy(&v, __builtin_assume_aligned(p.word, 16), sizeof v);
    return v;
  }
}
template <std::size_t kWords>
[[gnu::always_inline]] inline FaultSet<kWords> make_set(std::uint64_t w0, std::uint64_t w1) {
  if constexpr (kWords == 1)
    return w0;
  else
    return U64x2{w0, w1};
}
template <std::size_t kK>
[[gnu::always_inline]] inline std::uint64_t word_of(std::uint64_t s) {
  return kK == 0 ? s : 0;
}
template <std::size_t kK>
[[gnu::always_inline]] inline std::uint64_t word_of(const U64x2& s) {
  return s[kK];
}
template <std::size_t kWords>
[[gnu::always_inline]] inline std::uint64_t word_of_runtime(const FaultSet<kWords>& s,
                                                            std::size_t k) {
  if constexpr (kWords == 1)
    return k == 0 ? s : 0;
  else
    return s[k];
}
template <std::size_t kWords>
[[gnu::always_inline]] inline void store_set(Bitset& b, const FaultSet<kWords>& s) {
  b.words()[0] = word_of<0>(s);
  if constexpr (kWords == 2) b.words()[1] = word_of<1>(s);
}
template <std::size_t kWords, class F>
[[gnu::always_inline]] inline void for_each_bit(const FaultSet<kWords>& s, F&& f) {
  for (std::size_t w = 0; w < kWords; ++w)
    for (std::uint64_t bits = word_of_runtime<kWords>(s, w); bits; bits &= bits - 1)
      f(w * 64 + static_cast<std::size_t>(std::countr_zero(bits)));
}

// Population count without the popcnt instruction (the portable build has none, and
// std::popcount would call libgcc): the SWAR sum of bits.
[[gnu::always_inline]] inline std::size_t popcount_portable(std::uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
  return static_cast<std::size_t>((x * 0x0101010101010101ULL) >> 56);
}

double entropy_bits(std::span<const double> weights) {
  double total = 0;
  for (double w : weights) total += w;
  if (total <= 0) return 0;
  double h = 0;
  for (double w : weights)
    if (w > 0) h -= (w / total) * std::log2(w / total);
  return h;
}

double log_odds(double p) { return std::log(p / (1 - p)); }

// The group members' weights for the entropy: their priors (uniform if all are zero).
std::vector<double> group_weights(std::span<const std::size_t> faults,
                                  std::span<const double> priors) {
  std::vector<double> weights;
  weights.reserve(faults.size());
  double total = 0;
  for (std::size_t f : faults) {
    weights.push_back(priors[f]);
    total += priors[f];
  }
  if (total <= 0) std::fill(weights.begin(), weights.end(), 1.0);
  return weights;
}

std::size_t predicted_mode_of(const fml::Procedure& procedure, std::size_t mode) {
  const auto& modes = procedure.conditions.modes;
  if (modes.empty() || std::find(modes.begin(), modes.end(), mode) != modes.end()) return mode;
  return modes.front();
}

std::vector<RankedProcedure> rank_procedures(const fml::CompiledModel& model, std::size_t mode,
                                             std::span<const std::size_t> group,
                                             std::span<const double> weights, double group_h) {
  std::vector<RankedProcedure> ranked;
  if (group.size() < 2) return ranked;
  for (std::size_t r = 0; r < model.refinements.size(); ++r) {
    const auto& procedures = model.refinements[r].procedures;
    for (std::size_t p = 0; p < procedures.size(); ++p) {
      const fml::Procedure& procedure = procedures[p];
      const std::size_t pm = predicted_mode_of(procedure, mode);
      const fml::ModeMatrix& matrix = model.matrices[pm];
      // The predicted outcome for member i: the bits of its row on the procedure's tests.
      std::vector<std::pair<std::vector<bool>, std::size_t>> rows;
      rows.reserve(group.size());
      for (std::size_t i = 0; i < group.size(); ++i) {
        std::vector<bool> outcome;
        for (std::size_t t : procedure.enables)
          if (matrix.observable[t]) outcome.push_back(matrix.cover[t].test(group[i]));
        rows.emplace_back(std::move(outcome), i);
      }
      std::sort(rows.begin(), rows.end());
      std::vector<std::vector<std::size_t>> outcomes;
      double expected_h = 0;
      double total_w = 0;
      for (double w : weights) total_w += w;
      for (std::size_t a = 0; a < rows.size();) {
        std::size_t b = a;
        std::vector<std::size_t> members;
        std::vector<double> member_w;
        double mass = 0;
        while (b < rows.size() && rows[b].first == rows[a].first) {
          members.push_back(group[rows[b].second]);
          member_w.push_back(weights[rows[b].second]);
          mass += weights[rows[b].second];
          ++b;
        }
        expected_h += (mass / total_w) * entropy_bits(member_w);
        std::sort(members.begin(), members.end());
        outcomes.push_back(std::move(members));
        a = b;
      }
      if (outcomes.size() < 2) continue;  // cannot split: not offered
      std::sort(outcomes.begin(), outcomes.end());
      RankedProcedure rp;
      rp.procedure = {r, p};
      rp.information_gain_bits = std::max(0.0, group_h - expected_h);
      rp.cost = procedure.cost;
      rp.score = rp.information_gain_bits / (procedure.cost > 0 ? procedure.cost : 1.0);
      rp.predicted_mode = pm;
      rp.outcomes = std::move(outcomes);
      ranked.push_back(std::move(rp));
    }
  }
  std::sort(ranked.begin(), ranked.end(), [](const RankedProcedure& a, const RankedProcedure& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.procedure < b.procedure;
  });
  return ranked;
}

// ---- minimal hitting sets -------------------------------------------------------------------

// Depth-first enumeration of the minimal hitting sets of exactly `level` elements over small
// compressed conflicts. Each set is generated once: branching on the elements e_1..e_k of an
// unhit conflict, branch i takes e_i and forbids e_1..e_{i-1}. A branch is cut as soon as a
// chosen element loses its last private conflict (adding elements can never give it back).
class HittingSetSearch {
 public:
  HittingSetSearch(std::vector<Bitset> conflicts, std::size_t elements, std::size_t node_budget,
                   std::size_t want)
      : conflicts_(std::move(conflicts)),
        elements_(elements),
        budget_(node_budget),
        want_(want),
        forbidden_(elements) {}

  // Returns false when the budget ran out or `want` sets were found.
  bool run_level(std::size_t level) {
    level_ = level;
    current_.clear();
    forbidden_.clear();
    return visit();
  }
  std::size_t nodes() const { return nodes_; }
  // A new node budget, counted from the nodes spent so far.
  void set_budget(std::size_t more) { budget_ = nodes_ + more; }
  const std::vector<std::vector<std::size_t>>& found() const { return found_; }
  // Pairwise-disjoint conflicts, greedily: a lower bound on any hitting set's size.
  std::size_t disjoint_lower_bound(const std::vector<std::size_t>& unhit) const {
    Bitset used(elements_);
    std::size_t n = 0;
    for (std::size_t c : unhit)
      if (!conflicts_[c].intersects(used)) {
        used |= conflicts_[c];
        ++n;
      }
    return n;
  }
  std::vector<std::size_t> all_conflicts() const {
    std::vector<std::size_t> v(conflicts_.size());
    std::iota(v.begin(), v.end(), 0);
    return v;
  }

 private:
  bool visit() {
    if (nodes_ >= budget_) return false;
    ++nodes_;
    std::vector<std::size_t> unhit;
    for (std::size_t c = 0; c < conflicts_.size(); ++c) {
      bool hit = false;
      for (std::size_t e : current_)
        if (conflicts_[c].test(e)) {
          hit = true;
          break;
        }
      if (!hit) unhit.push_back(c);
    }
    if (unhit.empty()) {
      if (current_.size() == level_) {
        std::vector<std::size_t> set = current_;
        std::sort(set.begin(), set.end());
        found_.push_back(std::move(set));
        if (found_.size() >= want_) return false;
      }
      return true;  // smaller sets were found at an earlier level; supersets are not minimal
    }
    const std::size_t room = level_ - current_.size();
    if (room == 0 || disjoint_lower_bound(unhit) > room) return true;
    // Branch on the unhit conflict with the fewest allowed elements.
    std::size_t best = unhit.front();
    std::size_t best_allowed = elements_ + 1;
    for (std::size_t c : unhit) {
      const std::size_t allowed = (conflicts_[c] - forbidden_).count();
      if (allowed < best_allowed) {
        best_allowed = allowed;
        best = c;
      }
    }
    if (best_allowed == 0) return true;
    // Most frequent element (among unhit conflicts) first; ties by index.
    std::vector<std::pair<std::size_t, std::size_t>> order;  // (-frequency, element)
    (conflicts_[best] - forbidden_).for_each([&](std::size_t e) {
      std::size_t freq = 0;
      for (std::size_t c : unhit) freq += conflicts_[c].test(e) ? 1 : 0;
      order.emplace_back(elements_ - freq, e);
    });
    std::sort(order.begin(), order.end());
    std::vector<std::size_t> newly_forbidden;
    bool go_on = true;
    for (const auto& [neg_freq, e] : order) {
      (void)neg_freq;
      current_.push_back(e);
      if (every_chosen_has_private_conflict()) go_on = visit();
      current_.pop_back();
      if (!go_on) break;
      forbidden_.set(e);
      newly_forbidden.push_back(e);
    }
    for (std::size_t e : newly_forbidden) forbidden_.reset(e);
    return go_on;
  }

  bool every_chosen_has_private_conflict() const {
    for (std::size_t e : current_) {
      bool has_private = false;
      for (const Bitset& c : conflicts_) {
        if (!c.test(e)) continue;
        bool others = false;
        for (std::size_t o : current_)
          if (o != e && c.test(o)) {
            others = true;
            break;
          }
        if (!others) {
          has_private = true;
          break;
        }
      }
      if (!has_private) return false;
    }
    return true;
  }

  std::vector<Bitset> conflicts_;
  std::size_t elements_;
  std::size_t budget_;
  std::size_t want_;
  std::size_t level_ = 0;
  std::size_t nodes_ = 0;
  Bitset forbidden_;
  std::vector<std::size_t> current_;
  std::vector<std::vector<std::size_t>> found_;
};

// The conflicts split into connected parts: two conflicts are connected when they share an
// element. Parts in the order of their first conflict, conflicts in their given order.
std::vector<std::vector<Bitset>> connected_parts(std::vector<Bitset>& conflicts,
                                                 std::size_t elements) {
  std::vector<std::size_t> parent(conflicts.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](std::size_t c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  std::vector<std::size_t> owner(elements, Bitset::npos);  // first conflict holding e
  for (std::size_t c = 0; c < conflicts.size(); ++c)
    conflicts[c].for_each([&](std::size_t e) {
      if (owner[e] == Bitset::npos) {
        owner[e] = c;
        return;
      }
      const std::size_t a = root(c), b = root(owner[e]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    });
  std::vector<std::vector<Bitset>> parts;
  std::vector<std::size_t> part_of(conflicts.size(), Bitset::npos);
  for (std::size_t c = 0; c < conflicts.size(); ++c) {
    const std::size_t r = root(c);
    if (part_of[r] == Bitset::npos) {
      part_of[r] = parts.size();
      parts.emplace_back();
    }
    parts[part_of[r]].push_back(std::move(conflicts[c]));
  }
  return parts;
}

// Independent parts share no element, so the minimal hitting sets of all of them are exactly
// the unions of one minimal hitting set per part. Each part is searched on its own (with the
// room the others' lower bounds leave it), then the unions are listed by total cardinality,
// smallest first, as the single search would list them. A part cut by the budget or the count
// cap marks the result cut.
std::vector<std::vector<std::size_t>> hitting_sets_by_parts(std::vector<std::vector<Bitset>> parts,
                                                            std::size_t elements, std::size_t room,
                                                            const DiagnosisLimits& limits,
                                                            DiagnosesResult& result) {
  std::vector<HittingSetSearch> searches;
  std::vector<std::size_t> bound;
  std::size_t bound_sum = 0;
  for (auto& part : parts) {
    searches.emplace_back(std::move(part), elements, limits.node_budget, limits.max_diagnoses + 1);
    bound.push_back(searches.back().disjoint_lower_bound(searches.back().all_conflicts()));
    bound_sum += bound.back();
  }
  if (bound_sum > room) return {};  // proven: nothing within the cap
  std::size_t used = 0;
  std::vector<std::vector<std::vector<std::size_t>>> sets(searches.size());
  for (std::size_t i = 0; i < searches.size(); ++i) {
    HittingSetSearch& search = searches[i];
    search.set_budget(limits.node_budget > used ? limits.node_budget - used : 0);
    const std::size_t own_room = room - (bound_sum - bound[i]);
    for (std::size_t level = 1; level <= own_room; ++level)
      if (!search.run_level(level)) {
        result.status = EnumerationStatus::budget_exhausted;
        break;
      }
    used += search.nodes();
    sets[i] = search.found();  // by cardinality, smallest first
    if (sets[i].empty() && result.status == EnumerationStatus::complete) {
      result.nodes = used;
      return {};  // this part needs more than its room: no diagnosis within the cap
    }
  }
  result.nodes = used;
  std::vector<std::vector<std::size_t>> found;
  std::vector<std::size_t> chosen;
  // Every choice of one set per part whose sizes add up to exactly `total`.
  auto combine = [&](auto& self, std::size_t part, std::size_t left) -> bool {
    if (part == sets.size()) {
      if (left != 0) return true;
      found.push_back(chosen);
      std::sort(found.back().begin(), found.back().end());
      return found.size() <= limits.max_diagnoses;
    }
    for (const auto& set : sets[part]) {
      if (set.size() > left) break;  // sorted by size
      chosen.insert(chosen.end(), set.begin(), set.end());
      const bool go_on = self(self, part + 1, left - set.size());
      chosen.resize(chosen.size() - set.size());
      if (!go_on) return false;
    }
    return true;
  };
  for (std::size_t total = 1; total <= room; ++total)
    if (!combine(combine, 0, total)) break;
  return found;
}

void rank_diagnoses(std::vector<MinimalDiagnosis>& diagnoses) {
  std::sort(diagnoses.begin(), diagnoses.end(),
            [](const MinimalDiagnosis& a, const MinimalDiagnosis& b) {
              if (a.log_prior_odds != b.log_prior_odds) return a.log_prior_odds > b.log_prior_odds;
              if (a.faults.size() != b.faults.size()) return a.faults.size() < b.faults.size();
              return a.faults < b.faults;
            });
  if (diagnoses.empty()) return;
  const double top = diagnoses.front().log_prior_odds;
  double total = 0;
  for (const auto& d : diagnoses) total += std::exp(d.log_prior_odds - top);
  for (auto& d : diagnoses) d.probability = std::exp(d.log_prior_odds - top) / total;
}

// H(A) of a group from the members' priors (uniform if they sum to ≤ 0), computed exactly as
// entropy_bits(group_weights(faults, priors)) but without the vector.
double group_entropy(std::span<const std::size_t> faults, std::span<const double> priors) {
  if (faults.size() == 1) return 0;  // -(w/w)·log2(w/w) = 0 exactly, whatever the prior
  double total = 0;
  for (std::size_t f : faults) total += priors[f];
  const bool uniform = total <= 0;
  if (uniform) total = static_cast<double>(faults.size());
  if (total <= 0) return 0;
  double h = 0;
  for (std::size_t f : faults) {
    const double w = uniform ? 1.0 : priors[f];
    if (w > 0) h -= (w / total) * std::log2(w / total);
  }
  return h;
}

// The groups' entropies (groups of ≥ 2 members; a single fault's is 0) and, when the model
// has refinements, their ranked procedures, once the members are known.
void finish_partition(const fml::CompiledModel& model, std::size_t mode,
                      std::span<const double> priors, GroupPartition& p) {
  const bool rank = !model.refinements.empty();
  if (p.entropy_bits.size() < p.count) p.entropy_bits.resize(p.count);
  p.procedures.clear();
  if (rank)
    p.procedure_offsets.assign(p.count + 1, 0);
  else
    p.procedure_offsets.clear();
  for (std::size_t g = 0; g < p.count; ++g) {
    const std::span<const std::size_t> faults(p.members.data() + p.offsets[g],
                                              p.offsets[g + 1] - p.offsets[g]);
    if (faults.size() >= 2) {
      p.entropy_bits[g] = group_entropy(faults, priors);
      if (rank) {
        const std::vector<double> weights = group_weights(faults, priors);
        for (RankedProcedure& rp : rank_procedures(model, mode, faults, weights, p.entropy_bits[g]))
          p.procedures.push_back(std::move(rp));
      }
    }
    if (rank) p.procedure_offsets[g + 1] = static_cast<std::uint32_t>(p.procedures.size());
  }
}

// The ambiguity groups into `out` (storage reused; the vectors only grow). A suspect's known
// row is its row on the failed tests (no passed test covers a suspect), so the signature of a
// suspect is one bit per failed test.
void build_groups(const fml::CompiledModel& model, std::size_t mode, const LabelSets& labels,
                  std::span<const std::size_t> failed, std::span<const double> priors,
                  Diagnoser::GroupScratch& s, GroupPartition& out) {
  const Bitset& suspect = labels.suspect;
  s.fault_of.clear();
  s.words.clear();
  if (s.rank_of.size() < suspect.size()) s.rank_of.resize(suspect.size());
  for (std::size_t w = 0; w < suspect.word_count(); ++w) {
    Bitset::Word bits = suspect.words()[w];
    if (!bits) continue;
    s.words.push_back(static_cast<std::uint32_t>(w));
    while (bits) {
      const auto f = static_cast<std::uint32_t>(w * Bitset::kWordBits +
                                                static_cast<std::size_t>(std::countr_zero(bits)));
      s.rank_of[f] = static_cast<std::uint32_t>(s.fault_of.size());
      s.fault_of.push_back(f);
      bits &= bits - 1;
    }
  }
  const std::size_t suspects = s.fault_of.size();
  if (out.offsets.empty()) out.offsets.resize(1);
  out.offsets[0] = 0;
  out.count = 0;
  if (suspects == 0) {
    finish_partition(model, mode, priors, out);
    return;
  }
  const fml::ModeMatrix& matrix = model.matrices[mode];
  const std::size_t sig_words = std::max<std::size_t>(1, (failed.size() + 63) / 64);
  s.sig.assign(suspects * sig_words, 0);
  for (std::size_t k = 0; k < failed.size(); ++k) {
    const Bitset::Word* cover = matrix.cover[failed[k]].words();
    const std::uint64_t bit = std::uint64_t{1} << (k % 64);
    const std::size_t sig_word = k / 64;
    for (const std::uint32_t w : s.words) {
      Bitset::Word hit = cover[w] & suspect.words()[w];
      while (hit) {
        const std::size_t rank =
            s.rank_of[w * Bitset::kWordBits + static_cast<std::size_t>(std::countr_zero(hit))];
        s.sig[rank * sig_words + sig_word] |= bit;
        hit &= hit - 1;
      }
    }
  }
  // Sort the suspects by (signature, rank); equal signatures form a group, members ascending.
  s.order.resize(suspects);
  if (sig_words == 1) {
    s.keyed.resize(suspects);
    for (std::size_t r = 0; r < suspects; ++r)
      s.keyed[r] = {s.sig[r], static_cast<std::uint32_t>(r)};
    std::sort(s.keyed.begin(), s.keyed.end());
    for (std::size_t i = 0; i < suspects; ++i) s.order[i] = s.keyed[i].second;
  } else {
    std::iota(s.order.begin(), s.order.end(), 0u);
    std::sort(s.order.begin(), s.order.end(), [&](std::uint32_t a, std::uint32_t b) {
      for (std::size_t w = 0; w < sig_words; ++w)
        if (s.sig[a * sig_words + w] != s.sig[b * sig_words + w])
          return s.sig[a * sig_words + w] < s.sig[b * sig_words + w];
      return a < b;
    });
  }
  auto same_sig = [&](std::uint32_t a, std::uint32_t b) {
    for (std::size_t w = 0; w < sig_words; ++w)
      if (s.sig[a * sig_words + w] != s.sig[b * sig_words + w]) return false;
    return true;
  };
  s.runs.clear();
  for (std::size_t a = 0; a < suspects;) {
    std::size_t b = a + 1;
    while (b < suspects && same_sig(s.order[a], s.order[b])) ++b;
    s.runs.push_back(
        {s.fault_of[s.order[a]], static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)});
    a = b;
  }
  std::sort(s.runs.begin(), s.runs.end());  // groups ordered by their first fault
  if (out.members.size() < suspects) out.members.resize(suspects);
  if (out.offsets.size() < s.runs.size() + 1) out.offsets.resize(s.runs.size() + 1);
  std::size_t at = 0;
  for (std::size_t g = 0; g < s.runs.size(); ++g) {
    for (std::uint32_t i = s.runs[g][1]; i < s.runs[g][2]; ++i)
      out.members[at++] = s.fault_of[s.order[i]];
    out.offsets[g + 1] = static_cast<std::uint32_t>(at);
  }
  out.count = s.runs.size();
  finish_partition(model, mode, priors, out);
}

Diagnosis assemble(const fml::CompiledModel& model, std::size_t mode,
                   std::vector<TestResult> effective, const LabelSets& labels,
                   std::vector<ProcedureRef> active, double t_s, const DiagnosisLimits& limits) {
  Diagnosis d;
  d.mode = mode;
  d.t_s = t_s;
  std::sort(active.begin(), active.end());
  active.erase(std::unique(active.begin(), active.end()), active.end());
  d.active_procedures = std::move(active);
  const std::vector<double> priors = fault_priors(model);
  const fml::ModeMatrix& matrix = model.matrices[mode];
  DiagnosesResult md = minimal_diagnoses(matrix, labels, effective, priors, limits);
  d.faults.resize(model.faults.size());
  for (std::size_t f = 0; f < model.faults.size(); ++f) {
    FaultHealth& h = d.faults[f];
    h.label = labels.bad.test(f)       ? Label::bad
              : labels.suspect.test(f) ? Label::suspect
              : labels.good.test(f)    ? Label::good
                                       : Label::unknown;
    h.single_fault_candidate = labels.single_fault.test(f);
  }
  for (const auto& diag : md.diagnoses)
    for (std::size_t f : diag.faults) d.faults[f].in_minimal_diagnosis = true;
  if (md.status == EnumerationStatus::complete)
    for (auto& h : d.faults) h.redundant = h.label == Label::suspect && !h.in_minimal_diagnosis;
  d.components = component_labels(model, d.faults);
  d.groups = ambiguity_groups(model, mode, labels, effective);
  d.diagnoses = std::move(md.diagnoses);
  d.diagnoses_status = md.status;
  d.limits = limits;
  d.diagnosis_nodes = md.nodes;
  d.inconsistent_tests = labels.inconsistent_tests;
  d.effective_results = std::move(effective);
  return d;
}

}  // namespace

core::Result<void> check_input(const fml::CompiledModel& model, const DiagnosisInput& input) {
  const std::size_t tests = model.tests.size();
  const std::size_t faults = model.faults.size();
  if (model.matrices.size() != model.modes.size())
    return core::fail(core::ErrorKind::invalid,
                      fmt::format("the model has {} modes but {} D-matrices", model.modes.size(),
                                  model.matrices.size()));
  for (const fml::ModeMatrix& m : model.matrices) {
    if (m.cover.size() != tests || m.observable.size() != tests)
      return core::fail(core::ErrorKind::invalid,
                        fmt::format("the D-matrix of mode '{}' has {} rows for {} tests", m.mode,
                                    m.cover.size(), tests));
    for (const Bitset& row : m.cover)
      if (row.size() != faults)
        return core::fail(core::ErrorKind::invalid,
                          fmt::format("a D-matrix row of mode '{}' has {} columns for {} faults",
                                      m.mode, row.size(), faults));
  }
  for (const fml::Refinement& r : model.refinements)
    for (const fml::Procedure& p : r.procedures) {
      for (std::size_t t : p.enables)
        if (t >= tests)
          return core::fail(core::ErrorKind::invalid,
                            fmt::format("procedure '{}' enables test #{} of {}", p.id, t, tests));
      for (std::size_t m : p.conditions.modes)
        if (m >= model.modes.size())
          return core::fail(
              core::ErrorKind::invalid,
              fmt::format("procedure '{}' requires mode #{} of {}", p.id, m, model.modes.size()));
    }
  for (const fml::FaultInfo& f : model.faults)
    if (f.component != fml::kNone && f.component >= model.components.size())
      return core::fail(core::ErrorKind::invalid,
                        fmt::format("fault '{}' names component #{}", f.id, f.component));
  if (input.mode >= model.modes.size())
    return core::fail(core::ErrorKind::usage, fmt::format("mode #{} does not exist ({} modes)",
                                                          input.mode, model.modes.size()));
  if (input.observations.size() > tests)
    return core::fail(core::ErrorKind::usage,
                      fmt::format("{} results for {} tests", input.observations.size(), tests));
  for (const ProcedureRef& ref : input.active_procedures)
    if (ref.refinement >= model.refinements.size() ||
        ref.procedure >= model.refinements[ref.refinement].procedures.size())
      return core::fail(core::ErrorKind::usage, "an active procedure does not exist in the model");
  return {};
}

std::vector<TestResult> effective_results(const fml::CompiledModel& model, std::size_t mode,
                                          std::span<const Observation> observations,
                                          std::span<const ProcedureRef> active_procedures) {
  const std::vector<bool> enabled = enabled_tests(model, active_procedures);
  const fml::ModeMatrix& matrix = model.matrices[mode];
  std::vector<TestResult> out(model.tests.size(), TestResult::unknown);
  for (std::size_t t = 0; t < out.size(); ++t) {
    const TestResult raw = t < observations.size() ? observations[t].result : TestResult::unknown;
    out[t] = effective_result(model, matrix, enabled, t, raw);
  }
  return out;
}

void compute_labels(const fml::ModeMatrix& matrix, std::size_t fault_count,
                    std::span<const TestResult> effective, LabelSets& out,
                    std::vector<std::size_t>& failed) {
  failed.resize(effective.size());
  failed.resize(labels_from_rows(CoverRows{&matrix}, fault_count, effective, out, failed.data()));
}

LabelSets compute_labels(const fml::ModeMatrix& matrix, std::size_t fault_count,
                         std::span<const TestResult> effective) {
  LabelSets labels;
  std::vector<std::size_t> failed;
  compute_labels(matrix, fault_count, effective, labels, failed);
  return labels;
}

std::vector<AmbiguityGroup> ambiguity_groups(const fml::CompiledModel& model, std::size_t mode,
                                             const LabelSets& labels,
                                             std::span<const TestResult> effective) {
  std::vector<std::size_t> failed;
  for (std::size_t t = 0; t < effective.size(); ++t)
    if (effective[t] == TestResult::fail) failed.push_back(t);
  Diagnoser::GroupScratch scratch;
  GroupPartition partition;
  build_groups(model, mode, labels, failed, fault_priors(model), scratch, partition);
  return GroupsView(partition).to_values();
}

AmbiguityGroup GroupsView::Group::to_value() const {
  return {{faults.begin(), faults.end()}, entropy_bits, {procedures.begin(), procedures.end()}};
}

std::vector<AmbiguityGroup> GroupsView::to_values() const {
  std::vector<AmbiguityGroup> out;
  out.reserve(size());
  for (std::size_t g = 0; g < size(); ++g) out.push_back((*this)[g].to_value());
  return out;
}

void Diagnoser::load_mode(std::size_t mode) {
  const fml::ModeMatrix& matrix = model_->matrices[mode];
  const std::size_t faults = model_->faults.size();
  const std::size_t tests = matrix.cover.size();
  const std::size_t words = (faults + Bitset::kWordBits - 1) / Bitset::kWordBits;
  rows_.assign(tests * words, 0);
  for (std::size_t t = 0; t < tests; ++t)
    std::copy_n(matrix.cover[t].words(), words, rows_.data() + t * words);
  rows_mode_ = mode;
  failed_.assign(tests, 0);
  labels_.inconsistent_tests.reserve(tests);
  if (small_labels_) {
    inconsistent_.assign(tests, 0);
    fail_words_.assign(std::max<std::size_t>(2, (tests + 63) / 64), 0);
    for (Bitset* b :
         {&labels_.good, &labels_.bad, &labels_.suspect, &labels_.unknown, &labels_.single_fault})
      reset_to(*b, faults);
  }
  if (small_groups_) {
    // Rows as pairs; the union table padded to 32 chunks (128 tests; the padding rows are
    // empty), so that the kernel does a fixed 16 lookups per 64 tests.
    row_pairs_.assign(tests, {});
    for (std::size_t t = 0; t < tests; ++t)
      for (std::size_t w = 0; w < words; ++w) row_pairs_[t].word[w] = rows_[t * words + w];
    pass_pairs_.assign(32 * 16, {});
    for (std::size_t c = 0; c < 32; ++c)
      for (std::size_t m = 1; m < 16; ++m) {
        const detail::WordPair& rest = pass_pairs_[c * 16 + (m & (m - 1))];
        const std::size_t t = 4 * c + static_cast<std::size_t>(std::countr_zero(m));
        for (std::size_t w = 0; w < 2; ++w)
          pass_pairs_[c * 16 + m].word[w] = rest.word[w] | (t < tests ? row_pairs_[t].word[w] : 0);
      }
    column_pairs_.assign(faults, {});
    for (std::size_t t = 0; t < tests; ++t)
      matrix.cover[t].for_each([&](std::size_t f) {
        column_pairs_[f].word[t / Bitset::kWordBits] |= std::uint64_t{1} << (t % Bitset::kWordBits);
      });
  } else if (small_labels_) {
    // Entry m of chunk c = entry (m without its lowest bit) ∪ the row of that bit's test.
    const std::size_t chunks = (tests + 3) / 4;
    pass_table_.assign(chunks * 16 * words, 0);
    for (std::size_t c = 0; c < chunks; ++c)
      for (std::size_t m = 1; m < 16; ++m) {
        Bitset::Word* entry = pass_table_.data() + (c * 16 + m) * words;
        const Bitset::Word* rest = pass_table_.data() + (c * 16 + (m & (m - 1))) * words;
        const std::size_t t = 4 * c + static_cast<std::size_t>(std::countr_zero(m));
        for (std::size_t w = 0; w < words; ++w)
          entry[w] = rest[w] | (t < tests ? rows_[t * words + w] : 0);
      }
  }
}

namespace {

// Bit i of the PASS / FAIL masks: test i (word 0: tests 0–63, word 1: 64–127).
struct ResultMasks {
  std::uint64_t pass0 = 0, pass1 = 0, fail0 = 0, fail1 = 0;
  [[gnu::always_inline]] void put(std::size_t at, std::uint64_t pass, std::uint64_t fail) {
    if (at < 64) {
      pass0 |= pass << at;
      fail0 |= fail << at;
    } else {
      pass1 |= pass << (at - 64);
      fail1 |= fail << (at - 64);
    }
  }
};

// The masks of n ≤ 128 results, 16 per SSE2 compare (the tail by one overlapping load of the
// last 16), scalar where there is no SSE2 or fewer than 16 results.
[[gnu::always_inline]] inline ResultMasks result_masks_128(const TestResult* results,
                                                           std::size_t n) {
  ResultMasks m;
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128i pass_v = _mm_set1_epi8(static_cast<char>(TestResult::pass));
  const __m128i fail_v = _mm_set1_epi8(static_cast<char>(TestResult::fail));
  auto masks16 = [&](std::size_t from, std::size_t skip) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(results + from));
    const auto p = static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, pass_v)));
    const auto f = static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, fail_v)));
    m.put(from + skip, std::uint64_t{p} >> skip, std::uint64_t{f} >> skip);
  };
  for (; i + 16 <= n; i += 16) masks16(i, 0);
  if (i < n && n >= 16) {  // the last 16 results, of which the first 16 − (n − i) are done
    masks16(n - 16, 16 - (n - i));
    i = n;
  }
#endif
  for (; i < n; ++i)
    m.put(i, std::uint64_t{results[i] == TestResult::pass},
          std::uint64_t{results[i] == TestResult::fail});
  return m;
}

#if HAVEN_DIAGNOSIS_X86_DISPATCH
// The same with AVX2: 32 results per compare. (No lambda: a lambda does not inherit the
// target attribute.)
[[gnu::target("avx2"), gnu::always_inline]] inline void masks32(const TestResult* results,
                                                                std::size_t from, std::size_t skip,
                                                                ResultMasks& m) {
  const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(results + from));
  const auto p = static_cast<std::uint32_t>(_mm256_movemask_epi8(
      _mm256_cmpeq_epi8(v, _mm256_set1_epi8(static_cast<char>(TestResult::pass)))));
  const auto f = static_cast<std::uint32_t>(_mm256_movemask_epi8(
      _mm256_cmpeq_epi8(v, _mm256_set1_epi8(static_cast<char>(TestResult::fail)))));
  m.put(from + skip, std::uint64_t{p} >> skip, std::uint64_t{f} >> skip);
}

[[gnu::target("avx2"), gnu::always_inline]] inline ResultMasks result_masks_128_avx2(
    const TestResult* results, std::size_t n) {
  if (n < 32) return result_masks_128(results, n);
  ResultMasks m;
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) masks32(results, i, 0, m);
  if (i < n) masks32(results, n - 32, 32 - (n - i), m);  // the last 32; the first are done
  return m;
}
#endif

// Population count: the popcnt instruction in the dispatched build; else the SWAR sum of bits
// (the portable build has no popcnt, and std::popcount would call libgcc).
template <bool kPopcnt>
[[gnu::always_inline]] inline std::size_t popcount(std::uint64_t x) {
  if constexpr (kPopcnt) {
    return static_cast<std::size_t>(__builtin_popcountll(x));
  } else {
    x = x - ((x >> 1) & 0x5555555555555555ULL);
    x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
    x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    return static_cast<std::size_t>((x * 0x0101010101010101ULL) >> 56);
  }
}

}  // namespace

// The small-model kernel (≤ 128 faults and ≤ 128 tests), written once and compiled twice: the
// portable build (x86-64 baseline: SSE2), and, on x86-64 with GCC-style attributes, a build for
// AVX2 + BMI1/2 + POPCNT selected at run time (Diagnoser's constructor asks the CPU). The
// shared parts are always_inline, so each build compiles them with its own instruction set.
namespace detail {
struct SmallKernel {
  template <std::size_t kWords, bool kPopcnt>
  [[gnu::always_inline]] static inline void labels(Diagnoser& d, const ResultMasks& masks,
                                                   std::size_t n);
  template <bool kPopcnt>
  [[gnu::always_inline]] static inline void groups(Diagnoser& d, std::size_t mode);

  // The groups in a function of their own (not inlined into the labels): the one large
  // function spilled the group loop's pointers and flags to the stack.
  [[gnu::noinline]] static void groups_portable(Diagnoser& d, std::size_t mode) {
    groups<false>(d, mode);
  }
  // No suspect, no group (most runs): no call.
  [[gnu::always_inline]] static bool no_groups(Diagnoser& d, std::size_t mode) {
    const Bitset& suspect = d.labels_.suspect;
    Bitset::Word any = 0;
    for (std::size_t w = 0; w < suspect.word_count(); ++w) any |= suspect.words()[w];
    if (any != 0 || !d.model_->refinements.empty()) return false;
    d.groups_.offsets[0] = 0;
    d.groups_.count = 0;
    (void)mode;
    return true;
  }
  template <std::size_t kWords>
  static void run_portable(Diagnoser& d, std::size_t mode, std::span<const TestResult> effective) {
    labels<kWords, false>(d, result_masks_128(effective.data(), effective.size()),
                          effective.size());
    if (!no_groups(d, mode)) groups_portable(d, mode);
  }
#if HAVEN_DIAGNOSIS_X86_DISPATCH
  template <std::size_t kWords>
  [[gnu::target("avx2,bmi,bmi2,popcnt")]] static void run_avx2(
      Diagnoser& d, std::size_t mode, std::span<const TestResult> effective) {
    labels<kWords, true>(d, result_masks_128_avx2(effective.data(), effective.size()),
                         effective.size());
    if (!no_groups(d, mode)) groups_avx2(d, mode);
  }
  [[gnu::target("avx2,bmi,bmi2,popcnt"), gnu::noinline]] static void groups_avx2(Diagnoser& d,
                                                                                 std::size_t mode) {
    groups<true>(d, mode);
  }
#endif
};

// Labels, SF, inconsistent tests and the failed tests of a model with ≤ 128 faults (kWords ∈
// {1, 2} words per row) and ≤ 128 tests (every test mask two words), every set in locals.
//   1. PASS / FAIL masks (SSE2 or AVX2: 16 or 32 results per compare, the tail by one
//      overlapping load);
//   2. GOOD = OR of 16 table entries per 64 tests (two accumulators: the ORs are independent);
//   3. whichever is shorter, the failed tests or the faults not GOOD (NG):
//      test-major: per failed test C_t = cover ∩ NG; |C_t| ≤ 1 (rare) → BAD or inconsistent;
//        ∪ C_t = (∪ covers) ∩ NG and SF = (∩ covers) ∩ NG need no per-test AND-NOT;
//      fault-major: per NG fault its column on the failed tests m_f; two test masks count how
//        many NG faults each failed test sees (once, at least twice); then f ∈ ∪ C_t iff
//        m_f ≠ 0, f ∈ BAD iff m_f meets "exactly once", f ∈ SF iff m_f = FAIL; a failed test
//        seen by no NG fault is inconsistent.
//      On the benchmark's 10 %/10 % input NG holds ~2 faults against ~10 failed tests.
template <std::size_t kWords, bool kPopcnt>
inline void SmallKernel::labels(Diagnoser& d, const ResultMasks& masks, std::size_t n) {
  static_assert(kWords == 1 || kWords == 2);
  const std::uint64_t pass0 = masks.pass0, pass1 = masks.pass1, fail0 = masks.fail0,
                      fail1 = masks.fail1;
  using Set = FaultSet<kWords>;
  const detail::WordPair* table = d.pass_pairs_.data();
  Set good_a{}, good_b{};
  auto lookups = [&](std::uint64_t pass, const detail::WordPair* chunk) {
#pragma GCC unroll 8
    for (std::size_t j = 0; j < 16; j += 2) {
      good_a |= load_set<kWords>(chunk[16 * j + ((pass >> (4 * j)) & 15)]);
      good_b |= load_set<kWords>(chunk[16 * (j + 1) + ((pass >> (4 * j + 4)) & 15)]);
    }
  };
  lookups(pass0, table);
  if (n > 64) lookups(pass1, table + 16 * 16);
  const Set good = good_a | good_b;
  const std::size_t faults = d.labels_.good.size();
  const std::size_t tail = faults % Bitset::kWordBits;
  const std::uint64_t last_mask = tail != 0 ? (std::uint64_t{1} << tail) - 1 : ~std::uint64_t{0};
  const Set valid = make_set<kWords>(kWords == 1 ? last_mask : ~std::uint64_t{0}, last_mask);
  const Set not_good = ~good & valid;

  std::size_t* const failed = d.failed_.data();
  const std::size_t failed_count = popcount<kPopcnt>(fail0) + popcount<kPopcnt>(fail1);
  d.failed_count_ = failed_count;
  d.fail_words_[0] = fail0;
  d.fail_words_[1] = fail1;
  auto list_failed = [&] {
    std::size_t k = 0;
    for (std::uint64_t m = fail0; m; m &= m - 1)
      failed[k++] = static_cast<std::size_t>(std::countr_zero(m));
    for (std::uint64_t m = fail1; m; m &= m - 1)
      failed[k++] = 64 + static_cast<std::size_t>(std::countr_zero(m));
  };

  Set bad{}, conflict_union{}, sf{};
  std::uint64_t inconsistent0 = 0, inconsistent1 = 0;
  if (failed_count == 0) {  // nothing failed: no conflict, no candidate, no failed list
  } else if (popcount<kPopcnt>(word_of<0>(not_good)) +
                 (kWords == 2 ? popcount<kPopcnt>(word_of<1>(not_good)) : 0) >=
             failed_count) {
    // Test-major, straight from the FAIL bits (the list written on the way).
    Set cover_union{}, cover_meet = ~Set{};
    const detail::WordPair* rows = d.row_pairs_.data();
    std::size_t k = 0;
    auto failed_in_word = [&](std::uint64_t fail_w, std::size_t base, std::uint64_t& inconsistent) {
      for (std::uint64_t m = fail_w; m; m &= m - 1) {
        const std::size_t t = base + static_cast<std::size_t>(std::countr_zero(m));
        failed[k++] = t;
        const Set cover = load_set<kWords>(rows[t]);
        cover_union |= cover;
        cover_meet &= cover;
        const Set c = cover & not_good;  // C_t
        const std::uint64_t c0 = word_of<0>(c), c1 = word_of<1>(c), x = c0 | c1;
        if (((x & (x - 1)) | (c0 & c1)) == 0) {  // |C_t| ≤ 1: BAD, or (C_t = ∅) inconsistent
          bad |= c;
          inconsistent |= x == 0 ? m & (~m + 1) : 0;
        }
      }
    };
    failed_in_word(fail0, 0, inconsistent0);
    failed_in_word(fail1, 64, inconsistent1);
    conflict_union = cover_union & not_good;
    sf = cover_meet & not_good;
  } else {
    list_failed();
    {
      const detail::WordPair* columns = d.column_pairs_.data();
      std::uint64_t once0 = 0, once1 = 0, twice0 = 0, twice1 = 0;
      for_each_bit<kWords>(not_good, [&](std::size_t f) {
        const std::uint64_t m0 = columns[f].word[0] & fail0, m1 = columns[f].word[1] & fail1;
        twice0 |= once0 & m0;
        twice1 |= once1 & m1;
        once0 |= m0;
        once1 |= m1;
      });
      const std::uint64_t one0 = once0 & ~twice0, one1 = once1 & ~twice1;
      std::uint64_t union_w[2] = {0, 0}, bad_w[2] = {0, 0}, sf_w[2] = {0, 0};
      for (std::size_t w = 0; w < kWords; ++w)
        for (std::uint64_t bits = word_of_runtime<kWords>(not_good, w); bits; bits &= bits - 1) {
          const std::uint64_t bit = bits & (~bits + 1);
          const std::size_t f = w * 64 + static_cast<std::size_t>(std::countr_zero(bits));
          const std::uint64_t col0 = columns[f].word[0], col1 = columns[f].word[1];
          const std::uint64_t m0 = col0 & fail0, m1 = col1 & fail1;
          if (m0 | m1) union_w[w] |= bit;
          if ((m0 & one0) | (m1 & one1)) bad_w[w] |= bit;
          if (((fail0 & ~col0) | (fail1 & ~col1)) == 0) sf_w[w] |= bit;
        }
      conflict_union = make_set<kWords>(union_w[0], union_w[1]);
      bad = make_set<kWords>(bad_w[0], bad_w[1]);
      sf = make_set<kWords>(sf_w[0], sf_w[1]);
      inconsistent0 = fail0 & ~once0;
      inconsistent1 = fail1 & ~once1;
    }
  }
  store_set<kWords>(d.labels_.good, good);
  store_set<kWords>(d.labels_.bad, bad);
  store_set<kWords>(d.labels_.suspect, conflict_union & ~bad);
  store_set<kWords>(d.labels_.single_fault, sf);
  // BAD ⊆ ∪ C_t, so UNKNOWN = ¬(GOOD ∪ ∪ C_t); bits past the size stay zero.
  store_set<kWords>(d.labels_.unknown, ~(good | conflict_union) & valid);
  // Written in place from the mask (capacity reserved; no copy, which was a memmove call).
  std::vector<std::size_t>& inconsistent = d.labels_.inconsistent_tests;
  const std::size_t inconsistent_count =
      popcount<kPopcnt>(inconsistent0) + popcount<kPopcnt>(inconsistent1);
  if (inconsistent.size() != inconsistent_count) inconsistent.resize(inconsistent_count);
  std::size_t at = 0;
  for (std::uint64_t m = inconsistent0; m; m &= m - 1)
    inconsistent[at++] = static_cast<std::size_t>(std::countr_zero(m));
  for (std::uint64_t m = inconsistent1; m; m &= m - 1)
    inconsistent[at++] = 64 + static_cast<std::size_t>(std::countr_zero(m));
}

// Suspects in ascending order, each into the group of its signature (its column on the failed
// tests: a suspect is covered by no passed test, so that is its row on the known tests): the
// first suspect of a signature opens the group, so groups are numbered by their first fault
// and members come ascending. While every group so far has one member (the AOS hard case:
// all of them), the members are the suspects in order and nothing else is written; the first
// suspect that joins a group switches to counting, and the members are then regrouped by a
// counting sort.
template <bool kPopcnt>
inline void SmallKernel::groups(Diagnoser& d, std::size_t mode) {
  const Bitset& suspect = d.labels_.suspect;
  GroupPartition& out = d.groups_;
  out.offsets[0] = 0;
  bool any = false;
  for (std::size_t w = 0; w < suspect.word_count(); ++w) any = any || suspect.words()[w] != 0;
  if (!any) {
    out.count = 0;
    if (!d.model_->refinements.empty()) finish_partition(*d.model_, mode, d.priors_, out);
    return;
  }
  if (++d.generation_ == (std::uint32_t{1} << 24)) {  // tags wrapped: empty every slot once
    std::fill(d.slots_.begin(), d.slots_.end(), 0);
    d.generation_ = 1;
  }
  const std::uint32_t tag = d.generation_ << 8;
  // Base pointers in locals: the stores could alias the vectors, so the compiler would
  // otherwise reload every data pointer for each suspect.
  std::uint32_t* const slots = d.slots_.data();
  detail::WordPair* const group_sig = d.group_sig_.data();
  std::uint32_t* const group_of = d.group_of_.data();
  std::uint32_t* const group_size = d.group_size_.data();
  std::size_t* const ordered = d.members_scratch_.data();
  const detail::WordPair* const columns = d.column_pairs_.data();
  const std::uint64_t fail0 = d.fail_words_[0], fail1 = d.fail_words_[1];
  // The suspects in ascending order, one at a time.
  const Bitset::Word* const suspect_words = suspect.words();
  const std::size_t suspect_word_count = suspect.word_count();
  std::size_t word = 0;
  Bitset::Word bits = suspect_words[0];
  auto next_suspect = [&](std::size_t& f) {
    while (bits == 0) {
      if (++word == suspect_word_count) return false;
      bits = suspect_words[word];
    }
    f = word * Bitset::kWordBits + static_cast<std::size_t>(std::countr_zero(bits));
    bits &= bits - 1;
    return true;
  };
  // The slot of signature (s0, s1): its group, or the empty slot where it goes.
  auto probe = [&](std::uint64_t s0, std::uint64_t s1, std::size_t& h) -> std::uint32_t* {
    for (h = signature_slot(s0, s1);; h = (h + 1) & (kSignatureSlots - 1)) {
      std::uint32_t& slot = slots[h];
      if ((slot & ~std::uint32_t{0xFF}) != tag) return nullptr;  // empty this run
      const std::uint32_t g = slot & 0xFF;
      if (group_sig[g].word[0] == s0 && group_sig[g].word[1] == s1) return &slot;
    }
  };
  std::uint32_t count = 0, rank = 0;
  bool singletons = true;
  std::size_t f = 0;
  // While every group has one member, group r is suspect r: only the slot, the signature and
  // the suspect are written.
  while (next_suspect(f)) {
    const std::uint64_t s0 = columns[f].word[0] & fail0, s1 = columns[f].word[1] & fail1;
    std::size_t h = 0;
    if (const std::uint32_t* slot = probe(s0, s1, h); slot == nullptr) [[likely]] {
      slots[h] = tag | count;
      group_sig[count++] = {{s0, s1}};
      ordered[rank++] = f;
    } else {  // the first suspect to join a group: from here, count members per group
      singletons = false;
      for (std::uint32_t r = 0; r < rank; ++r) {
        group_of[r] = r;
        group_size[r] = 1;
      }
      const std::uint32_t g = *slot & 0xFF;
      group_of[rank] = g;
      ++group_size[g];
      ordered[rank++] = f;
      break;
    }
  }
  if (!singletons)
    while (next_suspect(f)) {
      const std::uint64_t s0 = columns[f].word[0] & fail0, s1 = columns[f].word[1] & fail1;
      std::size_t h = 0;
      std::uint32_t g = 0;
      if (const std::uint32_t* slot = probe(s0, s1, h); slot == nullptr) {
        g = count++;
        slots[h] = tag | g;
        group_sig[g] = {{s0, s1}};
        group_size[g] = 1;
      } else {
        g = *slot & 0xFF;
        ++group_size[g];
      }
      group_of[rank] = g;
      ordered[rank++] = f;
    }
  std::uint32_t* const offsets = out.offsets.data();
  if (singletons) {
    std::swap(out.members, d.members_scratch_);  // the suspects in order are the members
    for (std::uint32_t g = 0; g < count; ++g) offsets[g + 1] = g + 1;
  } else {
    for (std::uint32_t g = 0; g < count; ++g) {
      offsets[g + 1] = offsets[g] + group_size[g];
      group_size[g] = offsets[g];  // from here: where the group's next member goes
    }
    std::size_t* const members = out.members.data();
    for (std::uint32_t r = 0; r < rank; ++r) members[group_size[group_of[r]]++] = ordered[r];
  }
  out.count = count;
  if (!singletons || !d.model_->refinements.empty())
    finish_partition(*d.model_, mode, d.priors_, out);
}

}  // namespace detail

Diagnoser::Diagnoser(const fml::CompiledModel& model, Kernel kernel)
    : model_(&model), priors_(fault_priors(model)) {
  const std::size_t faults = model.faults.size();
  small_labels_ = kernel != Kernel::generic && faults > 0 && faults <= 2 * Bitset::kWordBits;
  small_groups_ = small_labels_ && model.tests.size() <= 2 * Bitset::kWordBits;
#if HAVEN_DIAGNOSIS_X86_DISPATCH
  __builtin_cpu_init();  // in case this runs in a static initialiser, before libgcc's
  avx2_ = small_groups_ && kernel == Kernel::automatic && __builtin_cpu_supports("avx2") &&
          __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") &&
          __builtin_cpu_supports("popcnt");
#endif
  if (small_groups_) {
    const bool one_word = faults <= Bitset::kWordBits;
    small_run_ =
        one_word ? &detail::SmallKernel::run_portable<1> : &detail::SmallKernel::run_portable<2>;
#if HAVEN_DIAGNOSIS_X86_DISPATCH
    if (avx2_)
      small_run_ = one_word ? &detail::SmallKernel::run_avx2<1> : &detail::SmallKernel::run_avx2<2>;
#endif
  }
  // At most one group per suspect: sized once, so run() never grows them.
  groups_.members.resize(faults);
  groups_.offsets.resize(faults + 1);
  groups_.entropy_bits.resize(faults);
  if (small_groups_) {
    slots_.assign(kSignatureSlots, 0);
    group_sig_.resize(faults);
    group_of_.resize(faults);
    group_size_.resize(faults);
    members_scratch_.resize(faults);
  }
}

void Diagnoser::run(std::size_t mode, std::span<const TestResult> effective) {
  assert(mode < model_->matrices.size());
  assert(effective.size() == model_->matrices[mode].cover.size());
  if (rows_mode_ != mode) load_mode(mode);  // a mode switch changes the matrix
  if (small_run_ != nullptr)
    small_run_(*this, mode, effective);  // chosen once: no size arithmetic per call
  else
    run_general(mode, effective);
}

void Diagnoser::run_general(std::size_t mode, std::span<const TestResult> effective) {
  const std::size_t faults = model_->faults.size();
  const std::size_t words = (faults + Bitset::kWordBits - 1) / Bitset::kWordBits;
  if (small_labels_) {
    failed_count_ =
        words == 1
            ? small_model_labels<1>(pass_table_.data(), rows_.data(), effective, labels_,
                                    failed_.data(), inconsistent_.data(), fail_words_.data())
            : small_model_labels<2>(pass_table_.data(), rows_.data(), effective, labels_,
                                    failed_.data(), inconsistent_.data(), fail_words_.data());
  } else {
    failed_count_ =
        labels_from_rows(FlatRows{rows_.data(), words}, faults, effective, labels_, failed_.data());
  }
  build_groups(*model_, mode, labels_, failed_tests(), priors_, scratch_, groups_);
}

DiagnosesResult minimal_hitting_sets(std::span<const Bitset> conflicts,
                                     std::span<const double> priors, const DiagnosisLimits& limits,
                                     bool split_components) {
  DiagnosesResult result;
  // Compress to the support (the faults some conflict holds): the search then works on a few
  // words whatever the model's size.
  std::vector<std::size_t> support;
  {
    Bitset all;
    for (const Bitset& c : conflicts) {
      if (all.size() != c.size()) all = Bitset(c.size());
      all |= c;
    }
    support = all.indices();
  }
  const std::size_t n = support.size();
  std::vector<Bitset> small;
  for (const Bitset& c : conflicts) {
    if (c.none()) continue;
    Bitset s(n);
    for (std::size_t i = 0; i < n; ++i)
      if (c.test(support[i])) s.set(i);
    small.push_back(std::move(s));
  }
  if (small.empty()) return result;  // nothing to explain: no diagnosis is listed
  // Drop duplicates and supersets: they are hit whenever a subset is.
  std::sort(small.begin(), small.end(), [](const Bitset& a, const Bitset& b) {
    const std::size_t ca = a.count(), cb = b.count();
    return ca != cb ? ca < cb : a < b;
  });
  std::vector<Bitset> minimal;
  for (Bitset& c : small) {
    bool dominated = false;
    for (const Bitset& m : minimal)
      if (m.is_subset_of(c)) {
        dominated = true;
        break;
      }
    if (!dominated) minimal.push_back(std::move(c));
  }
  // Forced singletons belong to every minimal diagnosis; conflicts they hit are done.
  Bitset forced(n);
  for (const Bitset& c : minimal)
    if (c.count() == 1) forced |= c;
  std::vector<Bitset> rest;
  for (Bitset& c : minimal)
    if (!c.intersects(forced)) rest.push_back(std::move(c));
  const std::size_t forced_count = forced.count();
  std::vector<std::vector<std::size_t>> found;
  if (forced_count <= limits.max_cardinality) {
    if (rest.empty()) {
      found.emplace_back();
    } else {
      const std::size_t room = limits.max_cardinality - forced_count;
      std::vector<std::vector<Bitset>> parts;
      if (split_components) parts = connected_parts(rest, n);
      if (parts.size() <= 1) {
        // connected_parts moved the conflicts into its one part (same order)
        if (parts.size() == 1) rest = std::move(parts.front());
        HittingSetSearch search(std::move(rest), n, limits.node_budget, limits.max_diagnoses + 1);
        bool finished = search.disjoint_lower_bound(search.all_conflicts()) > room;
        for (std::size_t level = 1; !finished && level <= room; ++level) {
          if (!search.run_level(level)) {
            result.status = EnumerationStatus::budget_exhausted;
            break;
          }
        }
        result.nodes = search.nodes();
        found = search.found();
      } else {
        found = hitting_sets_by_parts(std::move(parts), n, room, limits, result);
      }
    }
  }
  if (found.size() > limits.max_diagnoses) {
    found.resize(limits.max_diagnoses);
    result.status = EnumerationStatus::budget_exhausted;
  }
  for (const auto& set : found) {
    MinimalDiagnosis d;
    forced.for_each([&](std::size_t e) { d.faults.push_back(support[e]); });
    for (std::size_t e : set) d.faults.push_back(support[e]);
    std::sort(d.faults.begin(), d.faults.end());
    for (std::size_t f : d.faults) d.log_prior_odds += log_odds(priors[f]);
    result.diagnoses.push_back(std::move(d));
  }
  rank_diagnoses(result.diagnoses);
  return result;
}

DiagnosesResult minimal_diagnoses(const fml::ModeMatrix& matrix, const LabelSets& labels,
                                  std::span<const TestResult> effective,
                                  std::span<const double> priors, const DiagnosisLimits& limits) {
  std::vector<Bitset> conflicts;
  for (std::size_t t = 0; t < effective.size(); ++t)
    if (effective[t] == TestResult::fail) conflicts.push_back(matrix.cover[t] - labels.good);
  return minimal_hitting_sets(conflicts, priors, limits);
}

std::vector<double> fault_priors(const fml::CompiledModel& model) {
  std::vector<double> priors;
  priors.reserve(model.faults.size());
  for (const fml::FaultInfo& f : model.faults) {
    double p = f.prior.value_or(kDefaultPrior);
    if (!(p > 1e-12)) p = 1e-12;  // also catches NaN
    if (p > 1 - 1e-12) p = 1 - 1e-12;
    priors.push_back(p);
  }
  return priors;
}

std::vector<Label> component_labels(const fml::CompiledModel& model,
                                    std::span<const FaultHealth> faults) {
  const std::size_t n = model.components.size();
  std::vector<std::size_t> total(n, 0), good(n, 0), bad(n, 0), suspect(n, 0);
  for (std::size_t f = 0; f < faults.size(); ++f) {
    std::size_t c = model.faults[f].component;
    // Walk up the tree; the depth guard protects against a (malformed) parent cycle.
    for (std::size_t depth = 0; c != fml::kNone && c < n && depth <= n; ++depth) {
      ++total[c];
      good[c] += faults[f].label == Label::good;
      bad[c] += faults[f].label == Label::bad;
      suspect[c] += faults[f].label == Label::suspect;
      c = model.components[c].parent;
    }
  }
  std::vector<Label> out(n, Label::unknown);
  for (std::size_t c = 0; c < n; ++c) {
    if (bad[c])
      out[c] = Label::bad;
    else if (suspect[c])
      out[c] = Label::suspect;
    else if (total[c] > 0 && good[c] == total[c])
      out[c] = Label::good;
  }
  return out;
}

Diagnosis diagnose(const fml::CompiledModel& model, const DiagnosisInput& input,
                   const DiagnosisLimits& limits) {
  std::vector<TestResult> effective =
      effective_results(model, input.mode, input.observations, input.active_procedures);
  const LabelSets labels =
      compute_labels(model.matrices[input.mode], model.faults.size(), effective);
  return assemble(model, input.mode, std::move(effective), labels, input.active_procedures,
                  input.t_s, limits);
}

// ---- Reasoner --------------------------------------------------------------------------------

Reasoner::Reasoner(const fml::CompiledModel& model, std::size_t mode)
    : model_(&model),
      mode_(mode),
      raw_(model.tests.size()),
      latched_(model.tests.size(), false),
      enabled_(model.tests.size(), false),
      effective_(model.tests.size(), TestResult::unknown),
      pass_count_(model.faults.size(), 0) {
  assert(mode < model.matrices.size());
  recompute_all();
}

TestResult Reasoner::effective_of(std::size_t test) const {
  const TestResult raw = latched_[test] ? TestResult::fail : raw_[test].result;
  return effective_result(*model_, model_->matrices[mode_], enabled_, test, raw);
}

void Reasoner::apply(std::size_t test, TestResult now) {
  const TestResult before = effective_[test];
  if (before == now) return;
  const Bitset& cover = model_->matrices[mode_].cover[test];
  if (before == TestResult::pass)
    cover.for_each([&](std::size_t f) {
      if (--pass_count_[f] == 0) labels_.good.reset(f);
    });
  if (now == TestResult::pass)
    cover.for_each([&](std::size_t f) {
      if (pass_count_[f]++ == 0) labels_.good.set(f);
    });
  if (before == TestResult::fail)
    failed_.erase(std::lower_bound(failed_.begin(), failed_.end(), test));
  if (now == TestResult::fail)
    failed_.insert(std::lower_bound(failed_.begin(), failed_.end(), test), test);
  effective_[test] = now;
}

void Reasoner::recompute_failed() {
  derive_any(CoverRows{&model_->matrices[mode_]}, failed_, labels_);
}

void Reasoner::recompute_all() {
  const std::size_t faults = model_->faults.size();
  labels_.good = Bitset(faults);
  std::fill(pass_count_.begin(), pass_count_.end(), 0);
  std::fill(effective_.begin(), effective_.end(), TestResult::unknown);
  failed_.clear();
  for (std::size_t t = 0; t < effective_.size(); ++t) apply(t, effective_of(t));
  recompute_failed();
}

void Reasoner::set_mode(std::size_t mode) {
  assert(mode < model_->matrices.size());
  mode_ = mode;
  recompute_all();
}

void Reasoner::set_result(std::size_t test, Observation observation) {
  assert(test < raw_.size());
  raw_[test] = observation;
  // Only a FAIL that counts latches: an active test's result outside its procedure does not.
  if (model_->tests[test].latching && observation.result == TestResult::fail &&
      effective_result(*model_, model_->matrices[mode_], enabled_, test, TestResult::fail) ==
          TestResult::fail)
    latched_[test] = true;
  const TestResult before = effective_[test];
  apply(test, effective_of(test));
  if (before != effective_[test]) recompute_failed();
}

void Reasoner::clear_latch(std::size_t test) {
  assert(test < raw_.size());
  latched_[test] = false;
  const TestResult before = effective_[test];
  apply(test, effective_of(test));
  if (before != effective_[test]) recompute_failed();
}

void Reasoner::set_active_procedures(std::vector<ProcedureRef> procedures) {
  active_ = std::move(procedures);
  enabled_ = enabled_tests(*model_, active_);
  for (std::size_t t = 0; t < effective_.size(); ++t) apply(t, effective_of(t));
  recompute_failed();
}

Diagnosis Reasoner::diagnose(double t_s, const DiagnosisLimits& limits) const {
  return assemble(*model_, mode_, effective_, labels_, active_, t_s, limits);
}

}  // namespace haven::diagnosis
