#pragma once
// A small JSON reader that keeps the line and column of every value and key, so that readers at
// the edges can say where a problem is (nlohmann::json does not keep positions). RFC 8259;
// nesting deeper than 256 is refused (no stack exhaustion on hostile input). Every member of an
// object is kept, duplicates too, in file order: `find` answers the first, and a reader that
// must refuse duplicates sees them (core/json.hpp is the reader for documents that need no
// positions).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "haven/core/diagnostic.hpp"
#include "haven/core/error.hpp"

namespace haven::core {

struct JsonValue {
  enum class Type { null, boolean, number, string, array, object };
  Type type = Type::null;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> items;  // array
  // Object members in file order: keys[i] at key_positions[i] → values[i] (parallel vectors,
  // because a vector of pair<string, JsonValue> needs JsonValue complete here).
  struct Position {
    std::uint32_t line = 0;
    std::uint32_t column = 0;
  };
  std::vector<std::string> keys;
  std::vector<Position> key_positions;
  std::vector<JsonValue> values;
  std::uint32_t line = 0;
  std::uint32_t column = 0;

  bool is_null() const { return type == Type::null; }
  bool is_number() const { return type == Type::number; }
  bool is_string() const { return type == Type::string; }
  bool is_array() const { return type == Type::array; }
  bool is_object() const { return type == Type::object; }
  bool is_bool() const { return type == Type::boolean; }
  const JsonValue* find(std::string_view key) const;
};

std::string_view json_type_name(JsonValue::Type type);

// ErrorKind::parse with one located diagnostic on malformed input.
core::Result<JsonValue> parse_located_json(std::string_view text, const std::string& file);

// Typed access that records what is wrong, with the place, into `diags`.
class JsonReader {
 public:
  JsonReader(std::string file, core::Diagnostics& diags) : file_(std::move(file)), diags_(diags) {}
  core::SourceLocation at(const JsonValue& v) const { return {file_, v.line, v.column}; }
  core::Diagnostics& diags() { return diags_; }
  const std::string& file() const { return file_; }

  // The member, or nullptr (and an error when required).
  const JsonValue* member(const JsonValue& object, std::string_view key, bool required);
  const JsonValue* object(const JsonValue& object, std::string_view key, bool required);
  const JsonValue* array(const JsonValue& object, std::string_view key, bool required);
  std::optional<double> number(const JsonValue& object, std::string_view key, bool required);
  std::optional<std::string> string(const JsonValue& object, std::string_view key, bool required);
  std::optional<bool> boolean(const JsonValue& object, std::string_view key, bool required);
  // An array of strings (each other item is an error at its place and left out).
  std::optional<std::vector<std::string>> strings(const JsonValue& object, std::string_view key,
                                                  bool required);
  // A number value itself (null → NaN when `null_is_nan`).
  std::optional<double> as_number(const JsonValue& v, std::string_view what,
                                  bool null_is_nan = false);
  void error(const JsonValue& where, std::string message, std::string hint = {});

 private:
  std::string file_;
  core::Diagnostics& diags_;
};

}  // namespace haven::core
