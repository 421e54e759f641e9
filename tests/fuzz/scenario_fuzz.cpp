// fuzz-depends: sim
// fuzz-seeds: tests/fuzz/corpus/scenario examples/s1000/counterfactuals
// The scenario reader (docs/formats/scenario.md): any bytes give a scenario or located
// diagnostics, never a crash; an accepted scenario has its settings in their documented ranges
// and its faults and messages sorted by time.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto s = haven::sim::parse_scenario(text, "/fuzz/scenario.yaml");
  if (s) {
    if (!(s->dt_s >= 0.01 && s->dt_s <= 1)) std::abort();
    if (!std::isfinite(s->duration_s) || s->duration_s <= 0) std::abort();
    if (!(s->start_soc_fraction >= 0 && s->start_soc_fraction <= 1)) std::abort();
    const auto by_time = [](const auto& a, const auto& b) { return a.at_s < b.at_s; };
    if (!std::is_sorted(s->faults.begin(), s->faults.end(), by_time)) std::abort();
    if (!std::is_sorted(s->messages.begin(), s->messages.end(), by_time)) std::abort();
    for (const auto& f : s->faults)
      if (!std::isfinite(f.at_s)) std::abort();
  } else if (s.error().message.empty()) {
    std::abort();  // every rejection says why
  }
  return 0;
}
