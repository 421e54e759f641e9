#include "haven/monitor/replay.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace haven::monitor {

std::map<std::string, SignalType> input_types(const Spec& spec) {
  std::map<std::string, SignalType> out;
  for (const auto& in : spec.inputs) out.emplace(in.name, in.type);
  return out;
}

core::Result<void> replay(const Spec& spec, const Trace& trace, Monitor& monitor,
                          const std::function<void(std::int64_t step)>& after) {
  std::vector<std::size_t> column;
  for (const auto& in : spec.inputs) {
    const std::ptrdiff_t c = trace.column(in.name);
    if (c < 0)
      return core::fail(
          core::ErrorKind::usage,
          fmt::format("{}: no column '{}' for the spec's input", trace.file, in.name));
    column.push_back(static_cast<std::size_t>(c));
  }
  std::vector<Sample> row(spec.inputs.size());
  std::int64_t step = 0;
  for (const TraceRow& r : trace.rows) {
    std::fill(row.begin(), row.end(), Sample{0, Status::stale});
    for (; step < r.step; ++step) {  // skipped steps: nothing arrived
      monitor.step(row);
      if (after) after(step);
    }
    for (std::size_t j = 0; j < column.size(); ++j) row[j] = r.cells[column[j]];
    monitor.step(row);
    if (after) after(step);
    ++step;
  }
  monitor.finish();
  if (after) after(step);
  return {};
}

double step_time_s(const Trace& trace, std::int64_t step) {
  auto it = std::upper_bound(trace.rows.begin(), trace.rows.end(), step,
                             [](std::int64_t s, const TraceRow& r) { return s < r.step; });
  if (it == trace.rows.begin()) return static_cast<double>(step);
  --it;
  return it->t_s + static_cast<double>(step - it->step);
}

}  // namespace haven::monitor
