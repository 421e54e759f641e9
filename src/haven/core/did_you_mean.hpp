#pragma once
// Suggestions for misspelt names: the closest known name by edit distance, if close enough to be
// a plausible typo (distance ≤ max(1, length/3)).
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace haven::core {

std::size_t edit_distance(std::string_view a, std::string_view b);

std::optional<std::string> closest_name(std::string_view wanted,
                                        std::span<const std::string> known);

// "did you mean 'x'?" or "" — ready for Diagnostic::hint.
std::string did_you_mean(std::string_view wanted, std::span<const std::string> known);

}  // namespace haven::core
