#pragma once
// The error half of std::expected results across module APIs (house rule 5: no exceptions
// across modules). `kind` decides the CLI's exit code: invalid input that was read and judged
// bad → 1, everything that could not be read or parsed, or was used wrongly → 2.
#include <expected>
#include <string>

#include "haven/core/diagnostic.hpp"

namespace haven::core {

enum class ErrorKind {
  unreadable,  // a file that cannot be opened or read
  parse,       // syntax: the input is not in the expected format
  invalid,     // read and understood, but judged bad (an invalid model, an unsafe plan)
  usage,       // wrong arguments, unknown ids given by the caller
  internal,    // a broken invariant; a bug
};

struct Error {
  ErrorKind kind = ErrorKind::internal;
  std::string message;  // one line for the user
  Diagnostics details;  // every located problem, when there are several
};

template <typename T>
using Result = std::expected<T, Error>;

inline std::unexpected<Error> fail(ErrorKind kind, std::string message, Diagnostics details = {}) {
  return std::unexpected(Error{kind, std::move(message), std::move(details)});
}

// The exit code the `haven` executable uses for an error of this kind.
constexpr int exit_code(ErrorKind kind) { return kind == ErrorKind::invalid ? 1 : 2; }

}  // namespace haven::core
