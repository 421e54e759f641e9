#include "haven/core/json.hpp"

#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "haven/core/located_json.hpp"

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

namespace {

// Every key given a second time in its object, at that second place.
void report_duplicate_keys(const JsonValue& v, std::string_view file, Diagnostics& out) {
  for (std::size_t i = 0; i < v.keys.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (v.keys[j] != v.keys[i]) continue;
      out.error({std::string(file), v.key_positions[i].line, v.key_positions[i].column},
                fmt::format("key \"{}\" is given twice (first at line {}, column {})", v.keys[i],
                            v.key_positions[j].line, v.key_positions[j].column));
      break;
    }
  }
  for (const auto& member : v.values) report_duplicate_keys(member, file, out);
  for (const auto& item : v.items) report_duplicate_keys(item, file, out);
}

}  // namespace

Result<nlohmann::json> parse_json_document(std::string_view text, std::string_view file) {
  std::size_t offset = 0;
  std::string what;
  // nlohmann keeps the last of two equal keys without a word; which one the author meant cannot
  // be known, so a document with one is refused. The callback only notices; the located reader
  // (rarely run) says where.
  std::vector<std::set<std::string>> open_objects;
  bool duplicate = false;
  const nlohmann::json::parser_callback_t notice_duplicates =
      [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
        using Event = nlohmann::json::parse_event_t;
        if (event == Event::object_start) open_objects.emplace_back();
        if (event == Event::object_end && !open_objects.empty()) open_objects.pop_back();
        if (event == Event::key && !open_objects.empty() &&
            !open_objects.back().insert(parsed.get<std::string>()).second)
          duplicate = true;
        return true;
      };
  try {
    auto document = nlohmann::json::parse(text.begin(), text.end(), notice_duplicates);
    if (!duplicate) return document;
  } catch (const nlohmann::json::parse_error& e) {
    offset = e.byte > 0 ? e.byte - 1 : 0;
    what = e.what();
  } catch (const nlohmann::json::exception& e) {
    // out_of_range 406: a number too large for a double. nlohmann gives no position for it.
    what = e.what();
  }
  Diagnostics d;
  if (duplicate && what.empty()) {
    if (auto located = parse_located_json(text, std::string(file)))
      report_duplicate_keys(*located, file, d);
    if (d.has_errors()) return fail(ErrorKind::parse, fmt::format("{}: cannot parse", file), d);
    what = "a key is given twice in one object";
  }
  d.error(location_of_offset(text, file, offset), fmt::format("not valid JSON: {}", what));
  return fail(ErrorKind::parse, fmt::format("{}: cannot parse", file), d);
}

}  // namespace haven::core
