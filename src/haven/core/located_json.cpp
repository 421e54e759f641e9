#include "haven/core/located_json.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

namespace haven::core {

const JsonValue* JsonValue::find(std::string_view key) const {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (keys[i] == key) return &values[i];
  }
  return nullptr;
}

std::string_view json_type_name(JsonValue::Type type) {
  switch (type) {
    case JsonValue::Type::null: return "null";
    case JsonValue::Type::boolean: return "a boolean";
    case JsonValue::Type::number: return "a number";
    case JsonValue::Type::string: return "a string";
    case JsonValue::Type::array: return "an array";
    case JsonValue::Type::object: return "an object";
  }
  return "a value";
}

namespace {

constexpr int kMaxDepth = 256;

class Parser {
 public:
  Parser(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  core::Result<JsonValue> run() {
    // A UTF-8 byte order mark is tolerated.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") advance(3);
    JsonValue v;
    if (!value(v, 0)) return failure();
    skip_ws();
    if (pos_ < text_.size()) {
      problem("unexpected characters after the JSON value");
      return failure();
    }
    return v;
  }

 private:
  core::Result<JsonValue> failure() {
    core::Diagnostics d;
    d.error({file_, err_line_, err_col_}, err_);
    return core::fail(core::ErrorKind::parse, fmt::format("{}: not valid JSON", file_),
                      std::move(d));
  }

  void problem(std::string message) {
    if (!err_.empty()) return;
    err_ = std::move(message);
    err_line_ = line_;
    err_col_ = col_;
  }

  void advance(std::size_t n = 1) {
    for (std::size_t i = 0; i < n && pos_ < text_.size(); ++i) {
      if (text_[pos_] == '\n') {
        ++line_;
        col_ = 1;
      } else if ((static_cast<unsigned char>(text_[pos_]) & 0xC0) != 0x80) {
        ++col_;  // count code points, not UTF-8 continuation bytes
      }
      ++pos_;
    }
  }

  void skip_ws() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r')
        advance();
      else
        break;
    }
  }

  bool literal(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word) {
      problem(fmt::format("expected '{}'", word));
      return false;
    }
    advance(word.size());
    return true;
  }

  bool value(JsonValue& out, int depth) {
    skip_ws();
    out.line = line_;
    out.column = col_;
    if (pos_ >= text_.size()) {
      problem("unexpected end of input, expected a value");
      return false;
    }
    if (depth > kMaxDepth) {
      problem("nesting is too deep");
      return false;
    }
    const char c = text_[pos_];
    switch (c) {
      case '{': return object(out, depth);
      case '[': return array(out, depth);
      case '"': out.type = JsonValue::Type::string; return string(out.string);
      case 't':
        out.type = JsonValue::Type::boolean;
        out.boolean = true;
        return literal("true");
      case 'f':
        out.type = JsonValue::Type::boolean;
        out.boolean = false;
        return literal("false");
      case 'n': out.type = JsonValue::Type::null; return literal("null");
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return number(out);
        problem(fmt::format("unexpected character '{}', expected a value", printable(c)));
        return false;
    }
  }

  static std::string printable(char c) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) {
      return fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    }
    return std::string(1, c);
  }

  bool object(JsonValue& out, int depth) {
    out.type = JsonValue::Type::object;
    advance();  // {
    skip_ws();
    if (pos_ < text_.size() && text_[pos_] == '}') {
      advance();
      return true;
    }
    while (true) {
      skip_ws();
      if (pos_ >= text_.size() || text_[pos_] != '"') {
        problem("expected a key in double quotes");
        return false;
      }
      const JsonValue::Position key_at{line_, col_};
      std::string key;
      if (!string(key)) return false;
      skip_ws();
      if (pos_ >= text_.size() || text_[pos_] != ':') {
        problem("expected ':' after the key");
        return false;
      }
      advance();
      JsonValue v;
      if (!value(v, depth + 1)) return false;
      out.keys.push_back(std::move(key));
      out.key_positions.push_back(key_at);
      out.values.push_back(std::move(v));
      skip_ws();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        advance();
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == '}') {
        advance();
        return true;
      }
      problem("expected ',' or '}' in the object");
      return false;
    }
  }

  bool array(JsonValue& out, int depth) {
    out.type = JsonValue::Type::array;
    advance();  // [
    skip_ws();
    if (pos_ < text_.size() && text_[pos_] == ']') {
      advance();
      return true;
    }
    while (true) {
      JsonValue v;
      if (!value(v, depth + 1)) return false;
      out.items.push_back(std::move(v));
      skip_ws();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        advance();
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == ']') {
        advance();
        return true;
      }
      problem("expected ',' or ']' in the array");
      return false;
    }
  }

  static void utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out.push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  bool hex4(std::uint32_t& out) {
    out = 0;
    for (int i = 0; i < 4; ++i) {
      if (pos_ >= text_.size()) {
        problem("unterminated \\u escape");
        return false;
      }
      const char c = text_[pos_];
      int d = -1;
      if (c >= '0' && c <= '9')
        d = c - '0';
      else if (c >= 'a' && c <= 'f')
        d = c - 'a' + 10;
      else if (c >= 'A' && c <= 'F')
        d = c - 'A' + 10;
      if (d < 0) {
        problem("expected 4 hex digits after \\u");
        return false;
      }
      out = out * 16 + static_cast<std::uint32_t>(d);
      advance();
    }
    return true;
  }

  bool string(std::string& out) {
    advance();  // "
    while (true) {
      if (pos_ >= text_.size()) {
        problem("unterminated string");
        return false;
      }
      const char c = text_[pos_];
      if (c == '"') {
        advance();
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) {
        problem("control character in a string (escape it)");
        return false;
      }
      if (c != '\\') {
        out.push_back(c);
        advance();
        continue;
      }
      advance();
      if (pos_ >= text_.size()) {
        problem("unterminated escape");
        return false;
      }
      const char e = text_[pos_];
      advance();
      switch (e) {
        case '"': out.push_back('"'); break;
        case '\\': out.push_back('\\'); break;
        case '/': out.push_back('/'); break;
        case 'b': out.push_back('\b'); break;
        case 'f': out.push_back('\f'); break;
        case 'n': out.push_back('\n'); break;
        case 'r': out.push_back('\r'); break;
        case 't': out.push_back('\t'); break;
        case 'u': {
          std::uint32_t cp = 0;
          if (!hex4(cp)) return false;
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            std::uint32_t low = 0;
            if (text_.substr(pos_, 2) != "\\u") {
              problem("unpaired UTF-16 surrogate");
              return false;
            }
            advance(2);
            if (!hex4(low) || low < 0xDC00 || low > 0xDFFF) {
              problem("unpaired UTF-16 surrogate");
              return false;
            }
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            problem("unpaired UTF-16 surrogate");
            return false;
          }
          utf8(out, cp);
          break;
        }
        default: problem(fmt::format("unknown escape '\\{}'", printable(e))); return false;
      }
    }
  }

  bool number(JsonValue& out) {
    const std::size_t start = pos_;
    std::size_t p = pos_;
    auto digit = [&](std::size_t i) {
      return i < text_.size() && text_[i] >= '0' && text_[i] <= '9';
    };
    if (p < text_.size() && text_[p] == '-') ++p;
    if (!digit(p)) {
      problem("expected a digit");
      return false;
    }
    if (text_[p] == '0')
      ++p;
    else
      while (digit(p)) ++p;
    if (p < text_.size() && text_[p] == '.') {
      ++p;
      if (!digit(p)) {
        problem("expected a digit after '.'");
        return false;
      }
      while (digit(p)) ++p;
    }
    if (p < text_.size() && (text_[p] == 'e' || text_[p] == 'E')) {
      ++p;
      if (p < text_.size() && (text_[p] == '+' || text_[p] == '-')) ++p;
      if (!digit(p)) {
        problem("expected a digit in the exponent");
        return false;
      }
      while (digit(p)) ++p;
    }
    double v = 0;
    const auto r = std::from_chars(text_.data() + start, text_.data() + p, v);
    if (r.ec == std::errc::result_out_of_range || !std::isfinite(v)) {
      problem("number out of range");
      return false;
    }
    out.type = JsonValue::Type::number;
    out.number = v;
    advance(p - start);
    return true;
  }

  std::string_view text_;
  const std::string& file_;
  std::size_t pos_ = 0;
  std::uint32_t line_ = 1;
  std::uint32_t col_ = 1;
  std::string err_;
  std::uint32_t err_line_ = 0;
  std::uint32_t err_col_ = 0;
};

}  // namespace

core::Result<JsonValue> parse_located_json(std::string_view text, const std::string& file) {
  return Parser(text, file).run();
}

void JsonReader::error(const JsonValue& where, std::string message, std::string hint) {
  diags_.error(at(where), std::move(message), std::move(hint));
}

const JsonValue* JsonReader::member(const JsonValue& obj, std::string_view key, bool required) {
  if (!obj.is_object()) {
    error(obj, fmt::format("expected an object, got {}", json_type_name(obj.type)));
    return nullptr;
  }
  const JsonValue* v = obj.find(key);
  if (!v && required) error(obj, fmt::format("missing required key \"{}\"", key));
  // A second value for the same key is ambiguous (RFC 8259 leaves it to the reader): refused,
  // not silently dropped.
  std::optional<JsonValue::Position> first;
  for (std::size_t i = 0; i < obj.keys.size(); ++i) {
    if (obj.keys[i] != key) continue;
    const auto at = obj.key_positions[i];
    if (first)
      diags_.error({file_, at.line, at.column},
                   fmt::format("key \"{}\" is given twice (first at line {}, column {})", key,
                               first->line, first->column));
    else
      first = at;
  }
  return v;
}

const JsonValue* JsonReader::object(const JsonValue& obj, std::string_view key, bool required) {
  const JsonValue* v = member(obj, key, required);
  if (!v) return nullptr;
  if (!v->is_object()) {
    error(*v, fmt::format("\"{}\" must be an object, got {}", key, json_type_name(v->type)));
    return nullptr;
  }
  return v;
}

const JsonValue* JsonReader::array(const JsonValue& obj, std::string_view key, bool required) {
  const JsonValue* v = member(obj, key, required);
  if (!v) return nullptr;
  if (!v->is_array()) {
    error(*v, fmt::format("\"{}\" must be an array, got {}", key, json_type_name(v->type)));
    return nullptr;
  }
  return v;
}

std::optional<double> JsonReader::number(const JsonValue& obj, std::string_view key,
                                         bool required) {
  const JsonValue* v = member(obj, key, required);
  if (!v) return std::nullopt;
  if (!v->is_number()) {
    error(*v, fmt::format("\"{}\" must be a number, got {}", key, json_type_name(v->type)));
    return std::nullopt;
  }
  return v->number;
}

std::optional<std::string> JsonReader::string(const JsonValue& obj, std::string_view key,
                                              bool required) {
  const JsonValue* v = member(obj, key, required);
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    error(*v, fmt::format("\"{}\" must be a string, got {}", key, json_type_name(v->type)));
    return std::nullopt;
  }
  return v->string;
}

std::optional<bool> JsonReader::boolean(const JsonValue& obj, std::string_view key, bool required) {
  const JsonValue* v = member(obj, key, required);
  if (!v) return std::nullopt;
  if (!v->is_bool()) {
    error(*v, fmt::format("\"{}\" must be true or false, got {}", key, json_type_name(v->type)));
    return std::nullopt;
  }
  return v->boolean;
}

std::optional<std::vector<std::string>> JsonReader::strings(const JsonValue& obj,
                                                            std::string_view key, bool required) {
  const JsonValue* v = array(obj, key, required);
  if (!v) return std::nullopt;
  std::vector<std::string> out;
  for (const auto& item : v->items) {
    if (item.is_string())
      out.push_back(item.string);
    else
      error(item, fmt::format("\"{}\" must hold strings, got {}", key, json_type_name(item.type)));
  }
  return out;
}

std::optional<double> JsonReader::as_number(const JsonValue& v, std::string_view what,
                                            bool null_is_nan) {
  if (v.is_number()) return v.number;
  if (v.is_null() && null_is_nan) return std::nan("");
  error(v, fmt::format("{} must be a number, got {}", what, json_type_name(v.type)));
  return std::nullopt;
}

}  // namespace haven::core
