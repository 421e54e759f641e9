#pragma once
// A faithful re-implementation of the AOS-DR labelling loop (nasa/aos-dr,
// fsw/src/dr_process_d_matrix.c, `dr_process_d_matrix`), for the benchmarks only — never the
// product. It mirrors what AOS does on every wake-up (DR_Wakeup → DR_Diagnose), step for step:
//   0. check every test result is a valid enum value;                          O(T)
//   1. reset every failure mode to UNKNOWN (AOS keeps no state between cycles); O(F)
//   2. pass 1: for every test, for every failure mode, read d[f][t]; if set: PASS → GOOD
//      (always), FAIL → SUSPECT unless already GOOD;                            O(T·F)
//   3. pass 2: for every SUSPECT f, for every test t with d[f][t] and t FAILed, count the
//      failure modes of t that are SUSPECT or BAD; if that count is 1, f is BAD (first such
//      test wins).                                                               O(F·T·F)
// Data layout as in AOS (dr_d_matrix_tbl.h, dr_types.h):
//   * the D-matrix is `bool d_matrix[DR_MAX_FAILURE_MODES][DR_MAX_TESTS]`: one byte per cell,
//     rows are failure modes, and the row stride is the table's capacity DR_MAX_TESTS (100 in
//     AOS), not the number of tests in use — pass 1 walks a column with that stride;
//   * test results and failure modes are C enums (int-sized), PASS=0 FAIL=1 UNKNOWN=2 and
//     GOOD=0 SUSPECT=1 BAD=2 UNKNOWN=3;
//   * the output array is preallocated (AOS fills the failure-mode array of its diagnosis
//     message), so no allocation per cycle.
// AOS fixes DR_MAX_TESTS = DR_MAX_FAILURE_MODES = 100 at compile time; for larger benchmark
// sizes the table is what a rebuild with DR_MAX_TESTS = T would give (stride T).
// The result equals the closed form of shared/design/diagnosis.md (checked in the benchmark's
// set-up), which is what makes the timing comparison fair.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace haven::bench {

inline constexpr std::uint32_t kAosMaxTests = 100;  // DR_MAX_TESTS

enum class AosResult : std::uint32_t { pass = 0, fail = 1, unknown = 2, count = 3 };
enum class AosMode : std::uint32_t { good = 0, suspect = 1, bad = 2, unknown = 3, count = 4 };
enum class AosError : std::uint32_t { none = 0, wrong_num_tests, wrong_num_modes, invalid_result };

struct AosMatrix {
  std::uint32_t faults = 0;
  std::uint32_t tests = 0;
  std::uint32_t stride = kAosMaxTests;  // DR_MAX_TESTS: the row length of the table
  std::vector<std::uint8_t> d;          // d[f * stride + t], bool cells

  void resize(std::uint32_t f, std::uint32_t t) {
    faults = f;
    tests = t;
    stride = std::max(t, kAosMaxTests);
    d.assign(std::size_t{f} * stride, 0);
  }
  bool at(std::uint32_t f, std::uint32_t t) const { return d[std::size_t{f} * stride + t] != 0; }
  void set(std::uint32_t f, std::uint32_t t) { d[std::size_t{f} * stride + t] = 1; }
};

inline AosError aos_process(const AosMatrix& m, const std::vector<AosResult>& results,
                            std::vector<AosMode>& modes) {
  const std::uint32_t num_tests = static_cast<std::uint32_t>(results.size());
  if (modes.size() != m.faults) modes.resize(m.faults);  // the message buffer, sized once
  const std::uint32_t num_modes = static_cast<std::uint32_t>(modes.size());
  if (num_tests != m.tests) return AosError::wrong_num_tests;
  if (num_modes != m.faults) return AosError::wrong_num_modes;
  for (std::uint32_t i = 0; i < num_tests; ++i) switch (results[i]) {
      case AosResult::pass:
      case AosResult::fail:
      case AosResult::unknown: break;
      default: return AosError::invalid_result;
    }
  for (std::uint32_t i = 0; i < num_modes; ++i) modes[i] = AosMode::unknown;
  // pass 1 (process_single_test / set_failure_mode)
  for (std::uint32_t t = 0; t < num_tests; ++t) {
    const AosResult r = results[t];
    for (std::uint32_t f = 0; f < m.faults; ++f) {
      if (!m.at(f, t)) continue;
      switch (r) {
        case AosResult::pass: modes[f] = AosMode::good; break;
        case AosResult::fail:
          if (modes[f] != AosMode::good) modes[f] = AosMode::suspect;
          break;
        default: break;
      }
    }
  }
  // pass 2 (check_suspect_for_bad)
  for (std::uint32_t s = 0; s < num_modes; ++s) {
    if (modes[s] != AosMode::suspect) continue;
    for (std::uint32_t t = 0; t < m.tests; ++t) {
      if (!m.at(s, t) || results[t] != AosResult::fail) continue;
      std::uint32_t implicated = 0;
      for (std::uint32_t k = 0; k < m.faults; ++k)
        if (m.at(k, t) && (modes[k] == AosMode::suspect || modes[k] == AosMode::bad)) ++implicated;
      if (implicated == 1) {
        modes[s] = AosMode::bad;
        break;
      }
    }
  }
  return AosError::none;
}

}  // namespace haven::bench
