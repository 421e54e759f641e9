#pragma once
// Replaying a recorded trace through a monitor, off-board (the CLI, tests, benchmarks). On board
// the runtime calls Monitor::step with each live row instead.
#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "haven/monitor/monitor.hpp"
#include "haven/monitor/spec.hpp"
#include "haven/monitor/trace.hpp"

namespace haven::monitor {

// The declared inputs and their types, for parse_trace_csv's checks.
std::map<std::string, SignalType> input_types(const Spec& spec);

// Feeds every step of `trace` to `monitor` (steps skipped by `@T` rows carry no samples), then
// finishes it. `after` is called after each step with the step's index and once more after
// finish() with the trace's step count. The trace must have a column for every spec input
// (parse it with input_types(spec)); a missing one is ErrorKind::usage.
core::Result<void> replay(const Spec& spec, const Trace& trace, Monitor& monitor,
                          const std::function<void(std::int64_t step)>& after);

// The time stamp of a step: the row's t_s, or for a skipped step the last t_s plus the steps
// since (1 step = 1 s).
double step_time_s(const Trace& trace, std::int64_t step);

}  // namespace haven::monitor
