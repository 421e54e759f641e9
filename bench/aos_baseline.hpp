#pragma once
// A faithful re-implementation of the AOS-DR labelling loop (nasa/aos-dr,
// fsw/src/dr_process_d_matrix.c), for the benchmarks only — never the product. Same data layout
// (a dense row-major D-matrix d[f][t] of bytes) and the same two passes:
//   pass 1: for every test, for every fault it covers: PASS → GOOD (always), FAIL → SUSPECT
//           unless already GOOD;                                              O(T·F)
//   pass 2: for every SUSPECT f, for every failed test t covering f, count the faults of t that
//           are SUSPECT or BAD; if that count is 1, f is BAD.                  O(F·T·F)
// The result equals the closed form of shared/design/diagnosis.md (checked in the benchmark's
// set-up), which is what makes the timing comparison fair.
#include <cstdint>
#include <vector>

namespace haven::bench {

enum class AosResult : std::uint8_t { pass, fail, unknown };
enum class AosMode : std::uint8_t { unknown, good, suspect, bad };

struct AosMatrix {
  std::uint32_t faults = 0;
  std::uint32_t tests = 0;
  std::vector<std::uint8_t> d;  // d[f * tests + t]
  bool at(std::uint32_t f, std::uint32_t t) const { return d[std::size_t{f} * tests + t] != 0; }
};

inline void aos_process(const AosMatrix& m, const std::vector<AosResult>& results,
                        std::vector<AosMode>& modes) {
  modes.assign(m.faults, AosMode::unknown);
  for (std::uint32_t t = 0; t < m.tests; ++t) {
    for (std::uint32_t f = 0; f < m.faults; ++f) {
      if (!m.at(f, t)) continue;
      if (results[t] == AosResult::pass)
        modes[f] = AosMode::good;
      else if (results[t] == AosResult::fail && modes[f] != AosMode::good)
        modes[f] = AosMode::suspect;
    }
  }
  for (std::uint32_t s = 0; s < m.faults; ++s) {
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
}

}  // namespace haven::bench
