#pragma once
// Test-result files (docs/formats/test-results.md): string in, values out, no I/O.
//
//   JSON  {"tests.alt_consistency": "FAIL", "tests.gps_fix": {"result": "PASS", "t_s": 12.5}}
//   CSV   test,result[,t_s]      (optional header line; '#' starts a comment line)
//
// The format is told by the first non-blank character ('{' → JSON). Every problem is reported
// with its line and column (1-based, columns in bytes); syntax errors stop a JSON parse, every
// other problem (bad result word, duplicate test, bad time) is collected so that one run shows
// them all.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/diagnosis/diagnosis.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::diagnosis {

struct ResultEntry {
  std::string test_id;
  TestResult result = TestResult::unknown;
  std::optional<double> t_s;   // when the file gives one
  core::SourceLocation where;  // of the test id
};

// Parse errors are ErrorKind::parse with every located problem in `details`.
core::Result<std::vector<ResultEntry>> parse_results(std::string_view text,
                                                     std::string_view file_name);

// Maps ids to the model's tests: one Observation per model test (UNKNOWN, t = 0 when not
// given). Unknown ids are ErrorKind::usage, each located, with a did-you-mean hint.
core::Result<std::vector<Observation>> resolve_results(const std::vector<ResultEntry>& entries,
                                                       const fml::CompiledModel& model);

}  // namespace haven::diagnosis
