#pragma once
// One call to get a compiled model from a file, whatever the file is: FML YAML (loaded with its
// includes, validated, compiled) or a compiled JSON document (detected by content: a JSON object
// whose "format" is "haven-compiled-fml"). This is what the diagnosis, monitor and planning
// engineers call.
//
// Errors: unreadable file → ErrorKind::unreadable; YAML or JSON syntax, or a malformed compiled
// document → ErrorKind::parse; a model that parses but fails validation → ErrorKind::invalid
// with every located diagnostic (errors and warnings) in error.details. Warnings of a valid
// model go to `warnings` when given.
#include <filesystem>
#include <string>
#include <string_view>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"
#include "haven/fml/compile.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/fml/parse.hpp"

namespace haven::fml {

core::Result<CompiledModel> load_compiled_model(const std::filesystem::path& path,
                                                core::Diagnostics* warnings = nullptr);

// FML YAML text → compilation (model + propagation graph). `file_name` is used in diagnostics
// and to resolve includes through `read_include`.
core::Result<Compilation> load_model_text(
    std::string_view text, const std::string& file_name, core::Diagnostics* warnings = nullptr,
    const IncludeReader& read_include = disk_include_reader());

// An FML YAML file → compilation.
core::Result<Compilation> load_model_file(const std::filesystem::path& path,
                                          core::Diagnostics* warnings = nullptr);

}  // namespace haven::fml
