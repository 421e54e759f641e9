// fuzz-depends: planning
// fuzz-seeds: tests/fuzz/corpus/plan_json
// The plan JSON reader of `haven validate` (docs/formats/plan-json.md): any bytes give a plan
// or located diagnostics, never a crash; an accepted plan has finite step positions and times.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/planning/output.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto p = haven::planning::parse_plan_json(text, "fuzz.json", nullptr);
  if (p) {
    for (const auto& s : p->steps)
      if (!std::isfinite(s.position.east_m) || !std::isfinite(s.position.north_m) ||
          !std::isfinite(s.position.alt_amsl_m) || !std::isfinite(s.t_s))
        std::abort();
  } else if (p.error().message.empty()) {
    std::abort();
  }
  return 0;
}
