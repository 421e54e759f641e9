#include "haven/core/json.hpp"

#include <string>

#include <fmt/format.h>

namespace haven::core {

SourceLocation location_of_offset(std::string_view text, std::string_view file,
                                  std::size_t offset) {
  SourceLocation loc{std::string(file), 1, 1};
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++loc.line;
      loc.column = 1;
    } else {
      ++loc.column;
    }
  }
  return loc;
}

Result<nlohmann::json> parse_json_document(std::string_view text, std::string_view file) {
  std::size_t offset = 0;
  std::string what;
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    offset = e.byte > 0 ? e.byte - 1 : 0;
    what = e.what();
  } catch (const nlohmann::json::exception& e) {
    // out_of_range 406: a number too large for a double. nlohmann gives no position for it.
    what = e.what();
  }
  Diagnostics d;
  d.error(location_of_offset(text, file, offset), fmt::format("not valid JSON: {}", what));
  return fail(ErrorKind::parse, fmt::format("{}: cannot parse", file), d);
}

}  // namespace haven::core
