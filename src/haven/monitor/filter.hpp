#pragma once
// Preprocessing filters (the paper's R2U2 "PRE", Section 2.4): small stateful units that turn raw
// signals into the atoms of formulas. Each is registered by name behind one interface and all of
// them pass the same contract test (filter_test.cpp): deterministic, memory fixed at creation,
// an ok output is never NaN, boolean outputs are 0 or 1, and an input that is stale or in error
// makes the output stale or in error (error beating stale) for as long as it is remembered.
//
// In a spec a filter is a call: signal arguments are expressions, parameters are constants, in
// the order of `FilterKind::args` (e.g. `movavg(alt_baro_m, 5)`, `prev(0, alt_lidar_m)`).
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/monitor/truth.hpp"

namespace haven::monitor {

class Filter {
 public:
  virtual ~Filter() = default;
  // One step: this step's inputs (one per signal argument, in order) in, the output out.
  // Called exactly once per monitor step, in step order.
  virtual Sample step(std::span<const Sample> inputs) = 0;
};

enum class ArgKind : std::uint8_t { number, boolean, any, param };
enum class OutputKind : std::uint8_t { number, boolean, same_as_input };

struct FilterKind {
  std::string name;
  std::string summary;                 // one line, for docs and `haven monitor check`
  std::vector<ArgKind> args;           // the call's arguments in order
  std::vector<std::string> arg_names;  // same length as args
  OutputKind output = OutputKind::number;
  // Creates an instance from the constant parameters (in order of the `param` args); a bad
  // parameter is ErrorKind::parse with a message naming it.
  std::function<core::Result<std::unique_ptr<Filter>>(std::span<const double> params)> make;
  // After this many further steps of inputs that are all stale or in error, the output is too
  // (0 = at once; prev delays by 1). Checked by the contract test.
  std::function<std::size_t(std::span<const double> params)> memory_steps;
};

// Every registered filter, sorted by name.
const std::vector<FilterKind>& filter_kinds();
const FilterKind* find_filter(std::string_view name);
std::vector<std::string> filter_names();

}  // namespace haven::monitor
