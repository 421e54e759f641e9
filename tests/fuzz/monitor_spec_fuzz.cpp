// fuzz-depends: monitor fml core
// The monitor spec parser on arbitrary bytes: a spec or located errors, never a crash. Specs
// that parse (with small horizons) are also compiled and run for a few steps.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"

namespace {
std::uint64_t largest_bound(const haven::monitor::Expr& e) {
  std::uint64_t sum = e.hi;
  std::uint64_t child = 0;
  for (const auto& a : e.args) child = std::max(child, largest_bound(*a));
  return sum + child;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto spec = haven::monitor::parse_spec(text, "fuzz.c2po");
  if (!spec) {
    if (spec.error().details.items().empty()) __builtin_trap();
    return 0;
  }
  for (const auto& f : spec->formulas)
    if (largest_bound(*f.expr) > 4096) return 0;  // keep memory small; bounds are tested elsewhere
  auto monitor = haven::monitor::Monitor::create(*spec);
  if (!monitor) return 0;
  std::vector<haven::monitor::Sample> row(spec->inputs.size());
  for (int step = 0; step < 8; ++step) {
    for (std::size_t j = 0; j < row.size(); ++j)
      row[j] = {static_cast<double>((step + j) % 3),
                step % 4 == 3 ? haven::monitor::Status::stale : haven::monitor::Status::ok};
    monitor->step(row);
  }
  monitor->finish();
  return 0;
}
