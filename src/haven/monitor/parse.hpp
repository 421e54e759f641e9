#pragma once
// The monitor spec parser: haven's subset of R2U2's C2PO language plus the limit checker and the
// test bindings (docs/formats/monitor-spec.md). Every problem is a located diagnostic
// (file:line:col), all reported in one run; constructs of C2PO outside the subset are refused
// by name. Names must be declared before they are used.
#include <string>
#include <string_view>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/monitor/spec.hpp"

namespace haven::monitor {

// Largest interval bound accepted (bounds a formula's memory).
inline constexpr std::uint32_t kMaxIntervalBound = 1'000'000;
// Deepest nesting of operators and parentheses accepted in one expression (the parser and the
// engine's compiler recurse over it; real specifications nest a few levels).
inline constexpr int kMaxExpressionDepth = 200;

// Parses and checks `text`. On failure: ErrorKind::parse with every problem in `details`.
// Warnings (if any) are appended to `warnings` when given.
core::Result<Spec> parse_spec(std::string_view text, const std::string& file,
                              core::Diagnostics* warnings = nullptr);

core::Result<Spec> read_spec(const std::string& path, core::Diagnostics* warnings = nullptr);

}  // namespace haven::monitor
