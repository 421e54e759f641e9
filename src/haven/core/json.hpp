#pragma once
// One way to read a JSON document at the edges: nlohmann's parser with its exceptions turned into
// a located core::Error (kind parse). A syntax error is reported at its line and column; a number
// too large for a double (nlohmann's out_of_range 406) is a parse error too, never an escaping
// exception. A key given twice in one object is refused (nlohmann would keep the last without a
// word), located at its second place. Readers that need the position of every value use
// core/located_json.hpp.
#include <cstddef>
#include <string_view>

#include <nlohmann/json.hpp>

#include "haven/core/error.hpp"

namespace haven::core {

// Line and column (1-based) of a byte offset into text.
SourceLocation location_of_offset(std::string_view text, std::string_view file, std::size_t offset);

Result<nlohmann::json> parse_json_document(std::string_view text, std::string_view file);

}  // namespace haven::core
