#include "haven/monitor/trace.hpp"

#include <charconv>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "haven/core/file.hpp"

namespace haven::monitor {

std::ptrdiff_t Trace::column(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<std::ptrdiff_t>(i);
  return -1;
}

namespace {

constexpr std::size_t kMaxErrors = 50;

std::string_view trim(std::string_view s, std::size_t* lead = nullptr) {
  std::size_t a = 0;
  while (a < s.size() && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  std::size_t b = s.size();
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  if (lead) *lead = a;
  return s.substr(a, b - a);
}

struct Field {
  std::string_view text;
  std::uint32_t column;  // 1-based
};

std::vector<Field> split(std::string_view line, std::uint32_t first_column) {
  std::vector<Field> out;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = line.find(',', start);
    std::string_view raw = line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    std::size_t lead = 0;
    std::string_view t = trim(raw, &lead);
    out.push_back({t, static_cast<std::uint32_t>(first_column + start + lead)});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool is_name(std::string_view s) {
  if (s.empty()) return false;
  if (!(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.')) return false;
  return true;
}

// Parses one cell; returns an error message or "".
std::string parse_cell(std::string_view t, Sample& out) {
  if (t.empty()) {
    out = {0, Status::stale};
    return {};
  }
  if (t == "nan" || t == "NaN" || t == "NAN" || t == "-nan") {
    out = {0, Status::error};
    return {};
  }
  if (t == "true" || t == "TRUE" || t == "True") {
    out = {1, Status::ok};
    return {};
  }
  if (t == "false" || t == "FALSE" || t == "False") {
    out = {0, Status::ok};
    return {};
  }
  std::string_view num = t;
  if (!num.empty() && num[0] == '+') num.remove_prefix(1);
  double v = 0;
  auto res = std::from_chars(num.data(), num.data() + num.size(), v);
  if (res.ec != std::errc() || res.ptr != num.data() + num.size() || num.empty())
    return fmt::format("expected a number, true, false, nan or an empty cell, found '{}'", t);
  if (std::isnan(v)) {
    out = {0, Status::error};
    return {};
  }
  out = {v, Status::ok};
  return {};
}

}  // namespace

core::Result<Trace> parse_trace_csv(std::string_view text, const std::string& file,
                                    const std::map<std::string, SignalType>* types) {
  core::Diagnostics diag;
  Trace trace;
  trace.file = file;
  bool have_header = false;
  bool r2u2 = false;
  std::ptrdiff_t t_col = -1;
  std::vector<const SignalType*> col_types;
  std::int64_t next_step = 0;
  std::uint32_t line_no = 0;
  std::size_t pos = 0;
  auto error = [&](std::uint32_t line, std::uint32_t col, std::string msg, std::string hint = {}) {
    if (diag.error_count() < kMaxErrors)
      diag.error({file, line, col}, std::move(msg), std::move(hint));
  };
  while (pos <= text.size()) {
    if (diag.error_count() >= kMaxErrors) break;
    std::size_t nl = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
    ++line_no;
    std::size_t lead = 0;
    std::string_view body = trim(line, &lead);
    if (body.empty()) continue;
    if (!have_header) {
      std::uint32_t first_col = static_cast<std::uint32_t>(lead + 1);
      std::string_view names = body;
      if (body[0] == '#') {
        r2u2 = true;
        names.remove_prefix(1);
        first_col += 1;
      }
      std::set<std::string, std::less<>> seen;
      for (const Field& f : split(names, first_col)) {
        if (!is_name(f.text)) {
          error(line_no, f.column,
                fmt::format("expected a signal name in the header, found '{}'", f.text));
        } else if (seen.contains(f.text)) {
          error(line_no, f.column, fmt::format("signal '{}' appears twice in the header", f.text));
        }
        seen.insert(std::string(f.text));
        trace.columns.emplace_back(f.text);
      }
      have_header = true;
      t_col = trace.column("t_s");
      for (const auto& c : trace.columns) {
        const SignalType* ty = nullptr;
        if (types) {
          auto it = types->find(c);
          if (it != types->end()) ty = &it->second;
        }
        col_types.push_back(ty);
      }
      if (types) {
        for (const auto& [name, ty] : *types)
          if (!seen.contains(name))
            error(line_no, 1,
                  fmt::format("the header has no column '{}' that the spec declares", name));
      }
      continue;
    }
    if (body[0] == '#') continue;  // comment
    TraceRow row;
    row.line = line_no;
    std::uint32_t first_col = static_cast<std::uint32_t>(lead + 1);
    if (body[0] == '@') {
      std::size_t space = body.find_first_of(" \t");
      std::string_view stamp =
          body.substr(1, space == std::string_view::npos ? std::string_view::npos : space - 1);
      std::int64_t step = -1;
      auto res = std::from_chars(stamp.data(), stamp.data() + stamp.size(), step);
      if (res.ec != std::errc() || res.ptr != stamp.data() + stamp.size() || stamp.empty() ||
          step < 0) {
        error(line_no, first_col,
              fmt::format("expected a step number after '@', found '{}'", stamp));
        continue;
      }
      if (step < next_step) {
        error(line_no, first_col,
              fmt::format("step @{} does not come after step {}", step, next_step - 1),
              "event rows must have strictly increasing steps");
        continue;
      }
      if (step > kMaxTraceStep) {
        error(line_no, first_col,
              fmt::format("step @{} is beyond the largest step {}", step, kMaxTraceStep));
        continue;
      }
      row.step = step;
      if (space == std::string_view::npos) {
        body = {};
      } else {
        std::size_t l2 = 0;
        std::string_view rest = trim(body.substr(space), &l2);
        first_col += static_cast<std::uint32_t>(space + l2);
        body = rest;
      }
    } else {
      if (next_step > kMaxTraceStep) {
        error(line_no, first_col, fmt::format("trace longer than {} steps", kMaxTraceStep));
        break;
      }
      row.step = next_step;
    }
    next_step = row.step + 1;
    std::vector<Field> fields = split(body, first_col);
    if (fields.size() != trace.columns.size()) {
      error(line_no, first_col,
            fmt::format("expected {} cells (one per header column), found {}", trace.columns.size(),
                        fields.size()));
      continue;
    }
    row.cells.resize(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c) {
      std::string msg = parse_cell(fields[c].text, row.cells[c]);
      if (!msg.empty()) {
        error(line_no, fields[c].column, fmt::format("column '{}': {}", trace.columns[c], msg));
        continue;
      }
      const Sample s = row.cells[c];
      if (col_types[c] && s.status == Status::ok) {
        if (*col_types[c] == SignalType::boolean && s.value != 0 && s.value != 1)
          error(line_no, fields[c].column,
                fmt::format("column '{}' is bool: expected 0, 1, true or false, found '{}'",
                            trace.columns[c], fields[c].text));
        if (*col_types[c] == SignalType::integer &&
            (std::floor(s.value) != s.value || std::isinf(s.value)))
          error(line_no, fields[c].column,
                fmt::format("column '{}' is int: expected a whole number, found '{}'",
                            trace.columns[c], fields[c].text));
      }
    }
    row.t_s = static_cast<double>(row.step);
    if (t_col >= 0) {
      const Sample ts = row.cells[static_cast<std::size_t>(t_col)];
      if (ts.status != Status::ok) {
        error(line_no, fields[static_cast<std::size_t>(t_col)].column,
              "column 't_s' must hold a time stamp in every row");
      } else {
        if (!trace.rows.empty() && !(ts.value > trace.rows.back().t_s))
          error(line_no, fields[static_cast<std::size_t>(t_col)].column,
                fmt::format("t_s = {} does not increase (previous row: {})", ts.value,
                            trace.rows.back().t_s));
        row.t_s = ts.value;
      }
    }
    trace.rows.push_back(std::move(row));
  }
  if (!have_header) error(1, 1, "the trace is empty: expected a header line of signal names");
  (void)r2u2;
  if (diag.has_errors()) {
    std::string message = fmt::format("{}: {} error(s) in the trace", file, diag.error_count());
    return core::fail(core::ErrorKind::parse, std::move(message), std::move(diag));
  }
  return trace;
}

core::Result<Trace> read_trace_csv(const std::string& path,
                                   const std::map<std::string, SignalType>* types) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_trace_csv(*text, path, types);
}

}  // namespace haven::monitor
