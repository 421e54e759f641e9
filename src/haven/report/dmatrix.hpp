#pragma once
// The D-matrix of a compiled model in one mode as an HTML table: one row per test (active
// tests marked "AD", tests not observable in the mode greyed), one column per fault, a filled
// cell where the test detects the fault (D_m[t][f] = 1).
#include <cstddef>
#include <string>
#include <string_view>

#include "haven/fml/compiled_model.hpp"

namespace haven::report {

struct DMatrixTable {
  std::string html;  // the table (escaped), or empty when the mode is unknown
  std::string mode;  // the mode shown
  std::size_t tests_left_out = 0;
  std::size_t faults_left_out = 0;
};

// `mode` unknown to the model: the initial mode (modes[0]) is shown and `mode` says so.
DMatrixTable dmatrix_table(const fml::CompiledModel& model, std::string_view mode,
                           std::size_t max_tests, std::size_t max_faults);

}  // namespace haven::report
