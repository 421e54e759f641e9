// fuzz-depends: planning
// fuzz-seeds: tests/fuzz/corpus/health examples/s1000/health
// The HEALTH reader (docs/formats/health.md) and its matching with a model: any bytes give a
// Health whose labels and groups index the model, or located diagnostics — never a crash.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/planning/detail/test_fixtures.hpp"
#include "haven/planning/inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const haven::fml::CompiledModel model = haven::planning::testing::s1000_model();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto h = haven::planning::parse_health(text, "fuzz.json");
  if (!h) {
    if (h.error().details.empty()) std::abort();
    return 0;
  }
  auto resolved = haven::planning::resolve_health(*h, model);
  if (resolved) {
    if (resolved->labels.size() != model.faults.size()) std::abort();
    for (const auto& g : resolved->groups)
      for (std::size_t f : g.faults)
        if (f >= model.faults.size()) std::abort();
  }
  return 0;
}
