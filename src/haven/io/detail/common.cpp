#include "haven/io/detail/common.hpp"

#include <filesystem>

#include <fmt/format.h>

namespace haven::io::detail {

std::string file_stem(std::string_view file) {
  return std::filesystem::path(std::string(file)).stem().string();
}

std::unexpected<core::Error> parse_failure(const std::string& file, core::Diagnostics diags) {
  const std::size_t n = diags.error_count();
  return core::fail(core::ErrorKind::parse,
                    fmt::format("{}: {} problem{}", file, n, n == 1 ? "" : "s"), std::move(diags));
}

}  // namespace haven::io::detail
