#include "haven/diagnosis/results.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"

namespace haven::diagnosis {

namespace {

const std::array<std::string, 3> kResultWords = {"PASS", "FAIL", "UNKNOWN"};

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f)
      out += fmt::format("\\x{:02x}", u);
    else
      out += c;
  }
  if (out.size() > 60) out = out.substr(0, 57) + "...";
  return out;
}

std::string result_hint(std::string_view word) {
  std::string upper;
  for (char c : word) upper += (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
  if (parse_test_result(upper)) return fmt::format("did you mean '{}'?", upper);
  return core::did_you_mean(upper, kResultWords);
}

// Strict JSON number (RFC 8259 grammar), finite.
std::optional<double> parse_number(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && s[i] == '-') ++i;
  if (i >= s.size()) return std::nullopt;
  if (s[i] == '0')
    ++i;
  else if (s[i] >= '1' && s[i] <= '9')
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
  else
    return std::nullopt;
  if (i < s.size() && s[i] == '.') {
    ++i;
    const std::size_t digits = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
    if (i == digits) return std::nullopt;
  }
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    const std::size_t digits = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
    if (i == digits) return std::nullopt;
  }
  if (i != s.size()) return std::nullopt;
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

class Collector {
 public:
  explicit Collector(std::string_view file) : file_(file) {}
  void error(std::uint32_t line, std::uint32_t column, std::string message, std::string hint = {}) {
    diagnostics_.error({file_, line, column}, std::move(message), std::move(hint));
  }
  core::SourceLocation at(std::uint32_t line, std::uint32_t column) const {
    return {file_, line, column};
  }
  core::Diagnostics& diagnostics() { return diagnostics_; }

 private:
  std::string file_;
  core::Diagnostics diagnostics_;
};

// Records an entry unless its test was given before.
void add_entry(std::vector<ResultEntry>& entries, std::map<std::string, std::size_t>& seen,
               Collector& out, ResultEntry entry) {
  if (auto it = seen.find(entry.test_id); it != seen.end()) {
    const auto& first = entries[it->second].where;
    out.error(entry.where.line, entry.where.column,
              fmt::format("test '{}' is given twice (first at line {}, column {})",
                          printable(entry.test_id), first.line, first.column));
    return;
  }
  seen.emplace(entry.test_id, entries.size());
  entries.push_back(std::move(entry));
}

// ---- JSON: one flat object -------------------------------------------------------------------

class JsonReader {
 public:
  JsonReader(std::string_view text, Collector& out) : text_(text), out_(out) {}

  // False after a syntax error (already reported).
  bool parse(std::vector<ResultEntry>& entries) {
    std::map<std::string, std::size_t> seen;
    skip_ws();
    if (!expect('{', "'{' to open the object of test results")) return false;
    skip_ws();
    if (peek() == '}') {
      advance();
      return finish();
    }
    while (true) {
      skip_ws();
      const auto [line, column] = position();
      std::string id;
      if (!read_string(id, "a test id in double quotes")) return false;
      skip_ws();
      if (!expect(':', "':' after the test id")) return false;
      skip_ws();
      ResultEntry entry;
      entry.test_id = std::move(id);
      entry.where = out_.at(line, column);
      bool ok = true;
      if (!read_value(entry, ok)) return false;
      if (entry.test_id.empty()) {
        out_.error(line, column, "empty test id");
        ok = false;
      }
      if (ok) add_entry(entries, seen, out_, std::move(entry));
      skip_ws();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (!expect('}', "',' or '}' after a test result")) return false;
      return finish();
    }
  }

 private:
  bool finish() {
    skip_ws();
    if (pos_ < text_.size()) {
      error_here("unexpected text after the closing '}'");
      return false;
    }
    return true;
  }

  // A result: "PASS" or {"result": "PASS", "t_s": 1.5}. `ok` turns false on a semantic error.
  bool read_value(ResultEntry& entry, bool& ok) {
    if (peek() == '"') return read_result_word(entry, ok);
    if (peek() != '{') {
      error_here(
          "expected a result (\"PASS\", \"FAIL\" or \"UNKNOWN\") or an object "
          "{\"result\": …, \"t_s\": …}");
      return false;
    }
    advance();
    bool have_result = false;
    const auto [open_line, open_column] = position();
    skip_ws();
    if (peek() != '}') {
      while (true) {
        skip_ws();
        const auto [line, column] = position();
        std::string key;
        if (!read_string(key, "\"result\" or \"t_s\"")) return false;
        skip_ws();
        if (!expect(':', "':' after the key")) return false;
        skip_ws();
        if (key == "result") {
          if (have_result) {
            out_.error(line, column, "\"result\" is given twice");
            ok = false;
          }
          have_result = true;
          if (!read_result_word(entry, ok)) return false;
        } else if (key == "t_s") {
          const auto [nline, ncolumn] = position();
          const std::size_t start = pos_;
          while (pos_ < text_.size() &&
                 std::string_view("+-.0123456789eE").find(text_[pos_]) != std::string_view::npos)
            advance();
          const auto value = parse_number(text_.substr(start, pos_ - start));
          if (!value) {
            out_.error(nline, ncolumn, "expected a finite number of seconds for \"t_s\"");
            if (pos_ == start) return false;
            ok = false;
          } else {
            entry.t_s = value;
          }
        } else {
          out_.error(line, column, fmt::format("unknown key '{}'", printable(key)),
                     core::did_you_mean(key, std::array<std::string, 2>{"result", "t_s"}));
          return false;
        }
        skip_ws();
        if (peek() == ',') {
          advance();
          continue;
        }
        break;
      }
    }
    if (!expect('}', "',' or '}' in the result object")) return false;
    if (!have_result) {
      out_.error(open_line, open_column > 1 ? open_column - 1 : 1,
                 "the result object has no \"result\"");
      ok = false;
    }
    return true;
  }

  bool read_result_word(ResultEntry& entry, bool& ok) {
    const auto [line, column] = position();
    std::string word;
    if (!read_string(word, "a result in double quotes")) return false;
    if (const auto r = parse_test_result(word)) {
      entry.result = *r;
    } else {
      out_.error(
          line, column,
          fmt::format("'{}' is not a result (expected PASS, FAIL or UNKNOWN)", printable(word)),
          result_hint(word));
      ok = false;
    }
    return true;
  }

  bool read_string(std::string& out, std::string_view what) {
    if (peek() != '"') {
      error_here(fmt::format("expected {}", what));
      return false;
    }
    advance();
    while (true) {
      if (pos_ >= text_.size()) {
        error_here("unterminated string");
        return false;
      }
      const char c = text_[pos_];
      if (c == '"') {
        advance();
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) {
        error_here("control character in a string (escape it)");
        return false;
      }
      if (c != '\\') {
        out += c;
        advance();
        continue;
      }
      advance();
      if (pos_ >= text_.size()) {
        error_here("unterminated string");
        return false;
      }
      const char e = text_[pos_];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned cp = 0;
          if (!read_hex4(cp)) return false;
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            unsigned low = 0;
            if (pos_ + 1 >= text_.size() || text_[pos_ + 1] != '\\' || pos_ + 2 >= text_.size() ||
                text_[pos_ + 2] != 'u') {
              error_here("a high surrogate must be followed by a low one");
              return false;
            }
            advance();
            advance();
            if (!read_hex4(low)) return false;
            if (low < 0xDC00 || low > 0xDFFF) {
              error_here("invalid low surrogate");
              return false;
            }
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            error_here("a low surrogate without a high one");
            return false;
          }
          append_utf8(out, cp);
          break;
        }
        default:
          error_here(fmt::format("invalid escape '\\{}'", printable(std::string_view(&e, 1))));
          return false;
      }
      advance();
    }
  }

  // Reads the 4 hex digits after "\u"; leaves pos_ on the last digit.
  bool read_hex4(unsigned& cp) {
    for (int k = 0; k < 4; ++k) {
      advance();
      if (pos_ >= text_.size()) {
        error_here("unterminated \\u escape");
        return false;
      }
      const char h = text_[pos_];
      unsigned digit = 0;
      if (h >= '0' && h <= '9')
        digit = static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f')
        digit = static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        digit = static_cast<unsigned>(h - 'A' + 10);
      else {
        error_here("expected 4 hex digits after \\u");
        return false;
      }
      cp = cp * 16 + digit;
    }
    return true;
  }

  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  bool expect(char c, std::string_view what) {
    if (peek() != c) {
      error_here(fmt::format("expected {}", what));
      return false;
    }
    advance();
    return true;
  }
  void error_here(std::string message) {
    std::string found = pos_ >= text_.size()
                            ? std::string("end of input")
                            : fmt::format("'{}'", printable(text_.substr(pos_, 1)));
    out_.error(line_, column_, fmt::format("{}, found {}", message, found));
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void advance() {
    if (pos_ >= text_.size()) return;
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++pos_;
  }
  void skip_ws() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r'))
      advance();
  }
  std::pair<std::uint32_t, std::uint32_t> position() const { return {line_, column_}; }

  std::string_view text_;
  Collector& out_;
  std::size_t pos_ = 0;
  std::uint32_t line_ = 1;
  std::uint32_t column_ = 1;
};

// ---- CSV ---------------------------------------------------------------------------------------

struct Field {
  std::string_view text;
  std::uint32_t column = 1;
};

std::vector<Field> split_fields(std::string_view line) {
  std::vector<Field> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view raw = line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    std::size_t lead = 0;
    while (lead < raw.size() && (raw[lead] == ' ' || raw[lead] == '\t')) ++lead;
    std::size_t len = raw.size();
    while (len > lead && (raw[len - 1] == ' ' || raw[len - 1] == '\t')) --len;
    fields.push_back({raw.substr(lead, len - lead), static_cast<std::uint32_t>(start + lead + 1)});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const char x = (a[i] >= 'A' && a[i] <= 'Z') ? static_cast<char>(a[i] - 'A' + 'a') : a[i];
    if (x != b[i]) return false;
  }
  return true;
}

void parse_csv(std::string_view text, Collector& out, std::vector<ResultEntry>& entries) {
  std::map<std::string, std::size_t> seen;
  std::uint32_t line_no = 0;
  bool first_row = true;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t lead = 0;
    while (lead < line.size() && (line[lead] == ' ' || line[lead] == '\t')) ++lead;
    if (lead == line.size() || line[lead] == '#') continue;
    const std::vector<Field> fields = split_fields(line);
    if (first_row) {
      first_row = false;
      if (fields.size() >= 2 && equals_ignoring_case(fields[0].text, "test") &&
          equals_ignoring_case(fields[1].text, "result")) {
        if (fields.size() > 3 ||
            (fields.size() == 3 && !equals_ignoring_case(fields[2].text, "t_s")))
          out.error(line_no, fields.size() == 3 ? fields[2].column : fields[3].column,
                    "the header is 'test,result' or 'test,result,t_s'");
        continue;
      }
    }
    if (fields.size() < 2 || fields.size() > 3) {
      out.error(line_no,
                fields.size() < 2 ? static_cast<std::uint32_t>(line.size() + 1) : fields[3].column,
                fmt::format("expected 'test,result' or 'test,result,t_s', found {} field{}",
                            fields.size(), fields.size() == 1 ? "" : "s"));
      continue;
    }
    bool ok = true;
    ResultEntry entry;
    entry.test_id = std::string(fields[0].text);
    entry.where = out.at(line_no, fields[0].column);
    if (entry.test_id.empty()) {
      out.error(line_no, fields[0].column, "empty test id");
      ok = false;
    }
    if (const auto r = parse_test_result(fields[1].text)) {
      entry.result = *r;
    } else {
      out.error(line_no, fields[1].column,
                fmt::format("'{}' is not a result (expected PASS, FAIL or UNKNOWN)",
                            printable(fields[1].text)),
                result_hint(fields[1].text));
      ok = false;
    }
    if (fields.size() == 3) {
      if (const auto t = parse_number(fields[2].text)) {
        entry.t_s = t;
      } else {
        out.error(line_no, fields[2].column,
                  fmt::format("'{}' is not a finite number of seconds", printable(fields[2].text)));
        ok = false;
      }
    }
    if (ok) add_entry(entries, seen, out, std::move(entry));
  }
}

}  // namespace

core::Result<std::vector<ResultEntry>> parse_results(std::string_view text,
                                                     std::string_view file_name) {
  Collector out(file_name);
  std::vector<ResultEntry> entries;
  std::size_t first = 0;
  while (first < text.size() &&
         (text[first] == ' ' || text[first] == '\t' || text[first] == '\n' || text[first] == '\r'))
    ++first;
  if (first < text.size() && text[first] == '{') {
    JsonReader(text, out).parse(entries);
  } else {
    parse_csv(text, out, entries);
  }
  if (out.diagnostics().has_errors()) {
    // Counted before the diagnostics are moved into the error.
    const std::size_t n = out.diagnostics().error_count();
    return core::fail(
        core::ErrorKind::parse,
        fmt::format("{}: {} problem{} in the test results", file_name, n, n == 1 ? "" : "s"),
        std::move(out.diagnostics()));
  }
  return entries;
}

core::Result<std::vector<Observation>> resolve_results(const std::vector<ResultEntry>& entries,
                                                       const fml::CompiledModel& model) {
  std::vector<Observation> observations(model.tests.size());
  std::vector<std::string> known;
  known.reserve(model.tests.size());
  std::map<std::string_view, std::size_t> index;
  for (std::size_t t = 0; t < model.tests.size(); ++t) {
    known.push_back(model.tests[t].id);
    index.emplace(model.tests[t].id, t);
  }
  core::Diagnostics problems;
  for (const ResultEntry& e : entries) {
    const auto it = index.find(e.test_id);
    if (it == index.end()) {
      problems.error(e.where, fmt::format("unknown test '{}'", printable(e.test_id)),
                     core::did_you_mean(e.test_id, known));
      continue;
    }
    observations[it->second] = {e.result, e.t_s.value_or(0)};
  }
  if (problems.has_errors()) {
    const std::size_t n = problems.error_count();
    return core::fail(core::ErrorKind::usage,
                      fmt::format("{} unknown test id{} in the test results", n, n == 1 ? "" : "s"),
                      std::move(problems));
  }
  return observations;
}

}  // namespace haven::diagnosis
