#include "haven/diagnosis/diagnosis.hpp"

namespace haven::diagnosis {

std::string_view to_string(TestResult result) {
  switch (result) {
    case TestResult::pass: return "PASS";
    case TestResult::fail: return "FAIL";
    case TestResult::unknown: return "UNKNOWN";
  }
  return "UNKNOWN";
}

std::string_view to_string(Label label) {
  switch (label) {
    case Label::good: return "GOOD";
    case Label::bad: return "BAD";
    case Label::suspect: return "SUSPECT";
    case Label::unknown: return "UNKNOWN";
  }
  return "UNKNOWN";
}

std::string_view to_string(EnumerationStatus status) {
  return status == EnumerationStatus::complete ? "complete" : "budget_exhausted";
}

std::optional<TestResult> parse_test_result(std::string_view text) {
  if (text == "PASS") return TestResult::pass;
  if (text == "FAIL") return TestResult::fail;
  if (text == "UNKNOWN") return TestResult::unknown;
  return std::nullopt;
}

}  // namespace haven::diagnosis
