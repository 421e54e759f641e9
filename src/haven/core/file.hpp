#pragma once
// Whole-file reads and atomic writes for the edges (loaders, exporters, the CLI). The on-board
// core never calls these. An atomic write goes to a temporary file in the same folder, is flushed,
// then renamed over the target, so an interrupted run never leaves a half-written file.
#include <filesystem>
#include <string>
#include <string_view>

#include "haven/core/error.hpp"

namespace haven::core {

Result<std::string> read_text_file(const std::filesystem::path& path);

Result<void> write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace haven::core
