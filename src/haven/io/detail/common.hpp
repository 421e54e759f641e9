#pragma once
// Small helpers the world-format readers share.
#include <string>
#include <string_view>

#include "haven/core/error.hpp"

namespace haven::io::detail {

// "dir/s1000.plan" → "s1000".
std::string file_stem(std::string_view file);

// ErrorKind::parse carrying every diagnostic, with a one-line summary.
std::unexpected<core::Error> parse_failure(const std::string& file, core::Diagnostics diags);

}  // namespace haven::io::detail
