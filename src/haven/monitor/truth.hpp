#pragma once
// The value types every monitor stage shares.
//
// Temporal formulas are three-valued (Kleene): a verdict is true, false or unknown. The limit
// checker (the paper's cFS LC, Section 2.3) is four-valued: a watchpoint is TRUE, FALSE, ERROR or
// STALE. Both are carried by `Sample`: a value plus a status. A boolean sample is 0 or 1 with
// status ok; a stale or erroneous sample has no usable value and makes whatever depends on it
// unknown (never silently true or false).
#include <cstdint>
#include <string_view>

namespace haven::monitor {

enum class Truth : std::uint8_t { no = 0, yes = 1, unknown = 2 };

constexpr Truth truth_not(Truth a) {
  return a == Truth::unknown ? Truth::unknown : (a == Truth::yes ? Truth::no : Truth::yes);
}
constexpr Truth truth_and(Truth a, Truth b) {
  if (a == Truth::no || b == Truth::no) return Truth::no;
  if (a == Truth::unknown || b == Truth::unknown) return Truth::unknown;
  return Truth::yes;
}
constexpr Truth truth_or(Truth a, Truth b) {
  return truth_not(truth_and(truth_not(a), truth_not(b)));
}
constexpr Truth truth_of(bool b) { return b ? Truth::yes : Truth::no; }

// "true" / "false" / "unknown".
std::string_view to_string(Truth t);

enum class SignalType : std::uint8_t { boolean, integer, real };
std::string_view to_string(SignalType t);  // "bool" / "int" / "float"

// Status of a sample. Order matters for combination: error beats stale beats ok.
enum class Status : std::uint8_t { ok = 0, stale = 1, error = 2 };

struct Sample {
  double value = 0;
  Status status = Status::stale;  // a signal that never arrived is stale (watchpoints start STALE)
};

// The limit checker's four states of a boolean sample.
enum class LcState : std::uint8_t { false_state, true_state, error, stale };
constexpr LcState lc_state(Sample s) {
  if (s.status == Status::error) return LcState::error;
  if (s.status == Status::stale) return LcState::stale;
  return s.value != 0 ? LcState::true_state : LcState::false_state;
}
std::string_view to_string(LcState s);  // "TRUE" / "FALSE" / "ERROR" / "STALE"

constexpr Truth truth_of(Sample s) {
  return s.status != Status::ok ? Truth::unknown : truth_of(s.value != 0);
}

}  // namespace haven::monitor
