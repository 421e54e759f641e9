#pragma once
// Signal traces read from CSV (docs/formats/trace-csv.md).
//
// Two dialects, chosen by the first non-blank line:
//   * plain CSV: a header of names (`t_s,alt_baro_m,alt_lidar_m,…`), then one row per step;
//   * R2U2's: a header `# name,name,…`, then rows of values, where a row `@T v1,v2,…` is the
//     row of step T (T strictly increasing); the steps skipped carry no new samples.
// A cell is a number, `true`/`false`, `nan` (an erroneous sample: ERROR) or empty (no sample this
// step: the signal's last value ages toward its staleness limit). A column named `t_s` is the
// time stamp of the row in seconds; it is reported with results, not used as a signal unless the
// spec declares it. Every malformed cell is reported with its line and column, all at once.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/monitor/truth.hpp"

namespace haven::monitor {

struct TraceRow {
  std::int64_t step = 0;      // monitor step (row index, or T of an `@T` row)
  std::uint32_t line = 0;     // 1-based source line
  double t_s = 0;             // the `t_s` cell, or the step when there is none
  std::vector<Sample> cells;  // one per column: ok = a value, error = nan, stale = empty cell
};

struct Trace {
  std::string file;
  std::vector<std::string> columns;
  std::vector<TraceRow> rows;  // steps strictly increasing
  std::int64_t step_count() const { return rows.empty() ? 0 : rows.back().step + 1; }
  // Index of a column, or -1.
  std::ptrdiff_t column(std::string_view name) const;
};

// Largest step an `@T` row may name (bounds the work a trace can ask for).
inline constexpr std::int64_t kMaxTraceStep = 100'000'000;

// Parses a trace. When `types` is given, every cell of a column named there is checked against
// its type (bool: 0/1/true/false; int: an integer; float: any number), and every name in
// `types` must be a column. Errors are ErrorKind::parse with located details.
core::Result<Trace> parse_trace_csv(std::string_view text, const std::string& file,
                                    const std::map<std::string, SignalType>* types = nullptr);

core::Result<Trace> read_trace_csv(const std::string& path,
                                   const std::map<std::string, SignalType>* types = nullptr);

}  // namespace haven::monitor
