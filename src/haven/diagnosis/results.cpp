#include "haven/diagnosis/results.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/located_json.hpp"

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
  const std::string& file() const { return file_; }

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

const std::array<std::string, 2> kResultKeys = {"result", "t_s"};

std::string json_result_hint(const core::JsonValue& v) {
  return v.is_string() ? result_hint(v.string) : std::string();
}

// "PASS" or {"result": "PASS", "t_s": 1.5}; false (and the problem recorded) when it is neither.
bool read_json_result(const core::JsonValue& v, Collector& out, ResultEntry& entry) {
  const auto word = [&](const core::JsonValue& w) {
    if (const auto r = w.is_string() ? parse_test_result(w.string) : std::nullopt) {
      entry.result = *r;
      return true;
    }
    out.error(w.line, w.column,
              w.is_string() ? fmt::format("'{}' is not a result (expected PASS, FAIL or UNKNOWN)",
                                          printable(w.string))
                            : fmt::format("expected a result (PASS, FAIL or UNKNOWN), found {}",
                                          core::json_type_name(w.type)),
              json_result_hint(w));
    return false;
  };
  if (v.is_string()) return word(v);
  if (!v.is_object()) {
    out.error(v.line, v.column,
              fmt::format("expected a result (\"PASS\", \"FAIL\" or \"UNKNOWN\") or an object "
                          "{{\"result\": …, \"t_s\": …}}, found {}",
                          core::json_type_name(v.type)));
    return false;
  }
  bool ok = true;
  bool have_result = false;
  for (std::size_t k = 0; k < v.keys.size(); ++k) {
    const auto& key = v.keys[k];
    const auto [line, column] = v.key_positions[k];
    const core::JsonValue& value = v.values[k];
    const bool repeated = std::find(v.keys.begin(), v.keys.begin() + k, key) != v.keys.begin() + k;
    if (repeated && (key == "result" || key == "t_s")) {
      out.error(line, column, fmt::format("\"{}\" is given twice", key));
      ok = false;
    } else if (key == "result") {
      have_result = true;
      ok = word(value) && ok;
    } else if (key == "t_s") {
      if (value.is_number()) {
        entry.t_s = value.number;
      } else {
        out.error(value.line, value.column,
                  fmt::format("expected a finite number of seconds for \"t_s\", found {}",
                              core::json_type_name(value.type)));
        ok = false;
      }
    } else {
      out.error(line, column, fmt::format("unknown key '{}'", printable(key)),
                core::did_you_mean(key, kResultKeys));
      ok = false;
    }
  }
  if (!have_result) {
    out.error(v.line, v.column, "the result object has no \"result\"");
    ok = false;
  }
  return ok;
}

void parse_json(std::string_view text, Collector& out, std::vector<ResultEntry>& entries) {
  auto root = core::parse_located_json(text, out.file());
  if (!root) {
    out.diagnostics().append(root.error().details);
    return;
  }
  if (!root->is_object()) {
    out.error(root->line, root->column,
              fmt::format("expected an object of test results, found {}",
                          core::json_type_name(root->type)));
    return;
  }
  std::map<std::string, std::size_t> seen;
  for (std::size_t k = 0; k < root->keys.size(); ++k) {
    const auto [line, column] = root->key_positions[k];
    ResultEntry entry;
    entry.test_id = root->keys[k];
    entry.where = out.at(line, column);
    bool ok = read_json_result(root->values[k], out, entry);
    if (entry.test_id.empty()) {
      out.error(line, column, "empty test id");
      ok = false;
    }
    if (ok) add_entry(entries, seen, out, std::move(entry));
  }
}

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
    parse_json(text, out, entries);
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
