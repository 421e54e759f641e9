#pragma once
// Small CompiledModel builders for the diagnosis tests and benchmarks (not used by the
// product). A model from a 0/1 matrix given as one string per fault ("1101": the fault's row
// over tests T1..T4), one mode "m0", faults F1.., tests T1.., one component per fault.
#include <cassert>
#include <string>
#include <vector>

#include "haven/fml/compiled_model.hpp"

namespace haven::diagnosis::testing {

inline fml::CompiledModel model_from_rows(const std::vector<std::string>& fault_rows,
                                          std::size_t modes = 1) {
  fml::CompiledModel m;
  m.system = "test";
  const std::size_t faults = fault_rows.size();
  const std::size_t tests = faults == 0 ? 0 : fault_rows.front().size();
  for (std::size_t i = 0; i < modes; ++i) m.modes.push_back("m" + std::to_string(i));
  for (std::size_t f = 0; f < faults; ++f) {
    m.components.push_back({"C" + std::to_string(f + 1), fml::kNone});
    m.faults.push_back({"F" + std::to_string(f + 1), f, std::nullopt});
  }
  for (std::size_t t = 0; t < tests; ++t) m.tests.push_back({"T" + std::to_string(t + 1)});
  for (std::size_t i = 0; i < modes; ++i) {
    fml::ModeMatrix matrix;
    matrix.mode = m.modes[i];
    matrix.observable.assign(tests, true);
    matrix.cover.assign(tests, core::Bitset(faults));
    for (std::size_t f = 0; f < faults; ++f) {
      assert(fault_rows[f].size() == tests);
      for (std::size_t t = 0; t < tests; ++t)
        if (fault_rows[f][t] == '1') matrix.cover[t].set(f);
    }
    m.matrices.push_back(std::move(matrix));
  }
  return m;
}

}  // namespace haven::diagnosis::testing
