// fuzz-depends: planning
// fuzz-seeds: tests/fuzz/corpus/state examples/s1000/states
// The STATE reader (docs/formats/state.md): any bytes give a value or located diagnostics,
// never a crash; a value it accepts has finite numbers in range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/planning/inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto s = haven::planning::parse_state(text, "fuzz.json");
  if (s) {
    if (!std::isfinite(s->soc_fraction) || s->soc_fraction < 0 || s->soc_fraction > 1) std::abort();
    if (!std::isfinite(s->position.lat_deg) || std::abs(s->position.lat_deg) > 90) std::abort();
    if (!std::isfinite(s->altitude.value_m)) std::abort();
  } else if (s.error().details.empty()) {
    std::abort();  // every rejection is located
  }
  return 0;
}
