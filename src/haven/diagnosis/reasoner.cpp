#include "haven/diagnosis/reasoner.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <numeric>

#if defined(__SSE2__)
#include <emmintrin.h>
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

// The ambiguity group of a suspect from its signature (small-model kernel): a Fibonacci
// (multiplicative) hash of the two words folded into one, top 8 bits → one of 256 slots
// (≤ 128 groups, so the table is at most half full and linear probing stays short). Equal
// signatures are confirmed by comparing both words, so collisions cost time, never results.
inline std::size_t signature_slot(std::uint64_t s0, std::uint64_t s1) {
  return static_cast<std::size_t>(((s0 ^ std::rotl(s1, 31)) * 0x9E3779B97F4A7C15ULL) >> 56);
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

// A group's entropy and the procedures that split it, once its members are known.
void finish_group(const fml::CompiledModel& model, std::size_t mode, std::span<const double> priors,
                  AmbiguityGroup& group) {
  group.entropy_bits = group_entropy(group.faults, priors);
  if (model.refinements.empty() || group.faults.size() < 2) {
    group.procedures.clear();
  } else {
    const std::vector<double> weights = group_weights(group.faults, priors);
    group.procedures = rank_procedures(model, mode, group.faults, weights, group.entropy_bits);
  }
}

// The ambiguity groups into groups[0, n) (storage reused; the vector only grows), n returned.
// A suspect's known row is its row on the failed tests (no passed test covers a suspect), so
// the signature of a suspect is one bit per failed test.
std::size_t build_groups(const fml::CompiledModel& model, std::size_t mode, const LabelSets& labels,
                         std::span<const std::size_t> failed, std::span<const double> priors,
                         Diagnoser::GroupScratch& s, std::vector<AmbiguityGroup>& groups) {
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
  if (suspects == 0) return 0;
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
  if (groups.size() < s.runs.size()) groups.resize(s.runs.size());
  for (std::size_t g = 0; g < s.runs.size(); ++g) {
    AmbiguityGroup& group = groups[g];
    group.faults.clear();
    for (std::uint32_t i = s.runs[g][1]; i < s.runs[g][2]; ++i)
      group.faults.push_back(s.fault_of[s.order[i]]);
    finish_group(model, mode, priors, group);
  }
  return s.runs.size();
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
  std::vector<AmbiguityGroup> groups;
  const std::size_t n =
      build_groups(model, mode, labels, failed, fault_priors(model), scratch, groups);
  groups.resize(n);
  return groups;
}

Diagnoser::Diagnoser(const fml::CompiledModel& model, Kernel kernel)
    : model_(&model), priors_(fault_priors(model)) {
  const std::size_t faults = model.faults.size();
  small_labels_ = kernel == Kernel::automatic && faults > 0 && faults <= 2 * Bitset::kWordBits;
  small_groups_ = small_labels_ && model.tests.size() <= 2 * Bitset::kWordBits;
  if (small_groups_) {  // at most one group per fault: sized once, never grown by run()
    groups_.resize(faults);
    group_sig_.resize(faults);
    group_slot_.resize(faults);
    multi_.resize(faults);
  }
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
  if (small_groups_) {
    columns_.assign(2 * faults, 0);
    for (std::size_t t = 0; t < tests; ++t)
      matrix.cover[t].for_each([&](std::size_t f) {
        columns_[2 * f + t / Bitset::kWordBits] |= std::uint64_t{1} << (t % Bitset::kWordBits);
      });
  }
}

// Suspects in ascending order, each into the group of its signature (its column on the failed
// tests: a suspect is covered by no passed test, so that is its row on the known tests): the
// first suspect of a signature opens the group, so groups come out ordered by their first fault
// and members ascending, as build_groups sorts them.
void Diagnoser::run_small_groups(std::size_t mode) {
  const Bitset& suspect = labels_.suspect;
  // Base pointers in locals: the stores into the group vectors could alias the members, so
  // the compiler would otherwise reload every vector's data pointer for each suspect.
  std::uint8_t* const slots = slots_.data();
  std::uint8_t* const group_slot = group_slot_.data();
  std::array<std::uint64_t, 2>* const group_sig = group_sig_.data();
  AmbiguityGroup* const groups = groups_.data();
  std::uint32_t* const multi = multi_.data();
  const std::uint64_t* const columns = columns_.data();
  // Empty the slots the last run used: one by one when there were few (most runs: a 256-byte
  // fill would cost more than the groups), else all at once.
  const std::size_t last_count = group_count_;
  if (last_count > 16)
    slots_.fill(0);
  else
    for (std::size_t g = 0; g < last_count; ++g) slots[group_slot[g]] = 0;
  std::size_t count = 0, multi_count = 0;
  const std::uint64_t fail0 = fail_words_[0], fail1 = fail_words_[1];
  for (std::size_t w = 0; w < suspect.word_count(); ++w) {
    Bitset::Word bits = suspect.words()[w];
    while (bits) {
      const std::size_t f =
          w * Bitset::kWordBits + static_cast<std::size_t>(std::countr_zero(bits));
      bits &= bits - 1;
      const std::uint64_t s0 = columns[2 * f] & fail0, s1 = columns[2 * f + 1] & fail1;
      for (std::size_t h = signature_slot(s0, s1);; h = (h + 1) % slots_.size()) {
        const std::size_t slot = slots[h];
        if (slot == 0) {
          slots[h] = static_cast<std::uint8_t>(count + 1);
          group_slot[count] = static_cast<std::uint8_t>(h);
          group_sig[count] = {s0, s1};
          AmbiguityGroup& group = groups[count++];
          group.faults.clear();
          group.faults.push_back(f);  // capacity kept from earlier runs: no allocation
          group.entropy_bits = 0;     // what finish_group gives a single fault
          group.procedures.clear();
          break;
        }
        if (group_sig[slot - 1][0] == s0 && group_sig[slot - 1][1] == s1) {
          std::vector<std::size_t>& members = groups[slot - 1].faults;
          members.push_back(f);
          if (members.size() == 2) multi[multi_count++] = static_cast<std::uint32_t>(slot - 1);
          break;
        }
      }
    }
  }
  for (std::size_t i = 0; i < multi_count; ++i)
    finish_group(*model_, mode, priors_, groups[multi[i]]);
  group_count_ = count;
}

void Diagnoser::run(std::size_t mode, std::span<const TestResult> effective) {
  assert(mode < model_->matrices.size());
  assert(effective.size() == model_->matrices[mode].cover.size());
  if (rows_mode_ != mode) load_mode(mode);  // a mode switch changes the matrix
  const std::size_t faults = model_->faults.size();
  const std::size_t words = (faults + Bitset::kWordBits - 1) / Bitset::kWordBits;
  const FlatRows rows{rows_.data(), words};
  if (small_labels_) {
    failed_count_ =
        words == 1
            ? small_model_labels<1>(pass_table_.data(), rows_.data(), effective, labels_,
                                    failed_.data(), inconsistent_.data(), fail_words_.data())
            : small_model_labels<2>(pass_table_.data(), rows_.data(), effective, labels_,
                                    failed_.data(), inconsistent_.data(), fail_words_.data());
  } else {
    failed_count_ = labels_from_rows(rows, faults, effective, labels_, failed_.data());
  }
  if (small_groups_)
    run_small_groups(mode);
  else
    group_count_ = build_groups(*model_, mode, labels_, failed_tests(), priors_, scratch_, groups_);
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
