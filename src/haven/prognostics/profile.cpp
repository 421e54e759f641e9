#include "haven/prognostics/profile.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "haven/core/file.hpp"

namespace haven::prognostics {

namespace {

// Stops a hostile file from filling the diagnostics list.
constexpr std::size_t kMaxDiagnostics = 50;
constexpr std::size_t kMaxRows = 10'000'000;

struct Cell {
  std::string_view text;
  std::uint32_t column = 1;  // 1-based
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::vector<Cell> split(std::string_view line) {
  std::vector<Cell> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::string_view raw =
        line.substr(start, comma == std::string_view::npos ? line.size() - start : comma - start);
    // Column of the first non-blank character of the cell.
    std::size_t lead = 0;
    while (lead < raw.size() && (raw[lead] == ' ' || raw[lead] == '\t')) ++lead;
    cells.push_back({trim(raw), static_cast<std::uint32_t>(start + lead + 1)});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

bool parse_number(std::string_view text, double& value) {
  if (text.empty()) return false;
  if (text.front() == '+') text.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size() && std::isfinite(value);
}

}  // namespace

core::Result<Profile> parse_profile(std::string_view text, std::string_view file) {
  const std::string name(file);
  core::Diagnostics diagnostics;
  Profile profile;
  auto error = [&](std::uint32_t line, std::uint32_t column, std::string message) {
    if (diagnostics.error_count() < kMaxDiagnostics)
      diagnostics.error({name, line, column}, std::move(message));
  };

  std::vector<std::string> columns;
  struct Row {
    std::uint32_t line;
    std::uint32_t column;
    double t_s;
    double a, b, c;
  };
  std::vector<Row> rows;
  std::uint32_t line_number = 0;
  std::size_t pos = 0;
  bool header_seen = false;
  while (pos <= text.size()) {
    const std::size_t end = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, end == std::string_view::npos ? text.size() - pos : end - pos);
    pos = end == std::string_view::npos ? text.size() + 1 : end + 1;
    ++line_number;
    const std::string_view body = trim(line);
    if (body.empty() || body.front() == '#') continue;
    if (line.find('\0') != std::string_view::npos) {
      error(line_number, 1, "unexpected NUL byte");
      continue;
    }
    std::vector<Cell> cells = split(line);
    if (!header_seen) {
      header_seen = true;
      for (const Cell& c : cells) columns.emplace_back(c.text);
      if (columns == std::vector<std::string>{"t_s", "power_w"}) {
        profile.form = ProfileForm::power;
      } else if (columns == std::vector<std::string>{"t_s", "speed_mps", "climb_mps"} ||
                 columns == std::vector<std::string>{"t_s", "speed_mps", "climb_mps", "wind_mps"}) {
        profile.form = ProfileForm::kinematic;
      } else {
        error(line_number, 1,
              "expected a header 't_s,power_w' or 't_s,speed_mps,climb_mps[,wind_mps]', got '" +
                  std::string(body.substr(0, 80)) + "'");
        break;
      }
      continue;
    }
    if (rows.size() >= kMaxRows) {
      error(line_number, 1, fmt::format("more than {} rows", kMaxRows));
      break;
    }
    if (cells.size() != columns.size()) {
      error(line_number, 1,
            fmt::format("expected {} values ({}), got {}", columns.size(), fmt::join(columns, ","),
                        cells.size()));
      continue;
    }
    Row row{line_number, cells[0].column, 0, 0, 0, 0};
    double* slots[] = {&row.t_s, &row.a, &row.b, &row.c};
    bool good = true;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (!parse_number(cells[i].text, *slots[i])) {
        error(line_number, cells[i].column,
              fmt::format("{}: expected a finite number, got '{}'", columns[i],
                          std::string(cells[i].text.substr(0, 40))));
        good = false;
      }
    }
    if (!good) continue;
    if (profile.form == ProfileForm::power && row.a < 0.0) {
      error(line_number, cells[1].column, "power_w must be >= 0");
      continue;
    }
    if (profile.form == ProfileForm::kinematic && row.a < 0.0) {
      error(line_number, cells[1].column, "speed_mps must be >= 0");
      continue;
    }
    if (!rows.empty() && !std::isfinite(row.t_s - rows.back().t_s)) {
      error(line_number, cells[0].column, "t_s: the step from the previous row is too large");
      continue;
    }
    if (!rows.empty() && row.t_s <= rows.back().t_s) {
      error(line_number, cells[0].column,
            fmt::format("t_s must increase: {} after {}", row.t_s, rows.back().t_s));
      continue;
    }
    rows.push_back(row);
  }
  if (!header_seen)
    error(1, 1, "empty profile: expected a header and at least two rows");
  else if (!diagnostics.has_errors() && rows.size() < 2)
    error(line_number, 1, "a profile needs at least two rows (the last one marks the end)");

  if (diagnostics.has_errors())
    return core::fail(
        core::ErrorKind::parse,
        fmt::format("energy profile {}: {} problem(s)", name, diagnostics.error_count()),
        std::move(diagnostics));
  profile.start_t_s = rows.front().t_s;
  profile.segments.reserve(rows.size() - 1);
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
    Segment s;
    s.duration_s = rows[i + 1].t_s - rows[i].t_s;
    if (profile.form == ProfileForm::power) {
      s.power_w = rows[i].a;
    } else {
      s.ground_speed_mps = rows[i].a;
      s.climb_mps = rows[i].b;
      s.headwind_mps = columns.size() == 4 ? rows[i].c : 0.0;
    }
    profile.segments.push_back(s);
  }
  return profile;
}

core::Result<Profile> load_profile(const std::string& path) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_profile(*text, path);
}

}  // namespace haven::prognostics
