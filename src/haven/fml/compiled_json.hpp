#pragma once
// The compiled model as one versioned JSON document (schema: docs/formats/compiled-model.md),
// the only artifact the on-board parts load. Deterministic: the same model gives the same bytes.
// Reading checks the format tag, the schema version and every index, so a corrupt or foreign
// document is an error (ErrorKind::parse), never a crash or an out-of-range index later.
#include <string>
#include <string_view>

#include "haven/core/error.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::fml {

inline constexpr const char* kCompiledFormatTag = "haven-compiled-fml";

std::string to_json(const CompiledModel& model);

core::Result<CompiledModel> compiled_model_from_json(std::string_view text,
                                                     const std::string& file_name);

// True when `text` looks like a compiled-model JSON document (a JSON object whose "format" is
// kCompiledFormatTag) rather than FML YAML.
bool looks_like_compiled_json(std::string_view text);

}  // namespace haven::fml
