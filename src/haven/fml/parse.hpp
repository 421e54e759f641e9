#pragma once
// The FML YAML loader: text (and the files it includes) → ModelDecl, keeping the line and column
// of every element. It reports every structural problem of every file in one run: wrong types,
// unknown keys (with "did you mean"), duplicate keys, malformed names, bad numbers, include
// errors and cycles. Name resolution and the semantic checks are the compiler's (compile.hpp).
//
// Outcome:
//   - YAML syntax error in the root file or an included one → ErrorKind::parse, the located
//     problem in error.details;
//   - otherwise the ModelDecl; structural problems are errors appended to `diagnostics` (the
//     caller treats a model with errors as invalid, ErrorKind::invalid).
// Never throws; yaml-cpp exceptions are caught here.
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/fml/model.hpp"

namespace haven::fml {

// Reads an included file. The default reads from disk; the fuzzer passes one that refuses.
using IncludeReader = std::function<core::Result<std::string>(const std::filesystem::path&)>;

IncludeReader disk_include_reader();

// `file_name` is used in diagnostics and to resolve `include:` paths (relative to its folder).
core::Result<ModelDecl> parse_model(std::string_view text, const std::string& file_name,
                                    core::Diagnostics& diagnostics,
                                    const IncludeReader& read_include = disk_include_reader());

// True when `text` is an identifier `[a-z][a-z0-9_]*`.
bool is_identifier(std::string_view text);

}  // namespace haven::fml
