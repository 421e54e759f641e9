// fuzz-depends: diagnosis fml core
// fuzz-seeds: examples/s1000/results
// The test-result parser (JSON or CSV) on arbitrary bytes: it must never crash, hang or read out
// of bounds; every error it reports must carry a location; what it accepts must resolve against
// a model without trouble.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/diagnosis/results.hpp"

namespace {

const haven::fml::CompiledModel& model() {
  static const haven::fml::CompiledModel m = [] {
    haven::fml::CompiledModel x;
    x.modes = {"m"};
    for (const char* id : {"T1", "T2", "tests.alt_consistency", "tests.ad_lidar_tracks_climb"})
      x.tests.push_back({id});
    return x;
  }();
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto parsed = haven::diagnosis::parse_results(text, "fuzz");
  if (!parsed) {
    if (parsed.error().details.empty()) std::abort();
    for (const auto& d : parsed.error().details.items())
      if (d.location.line == 0 || d.location.column == 0) std::abort();
    return 0;
  }
  const auto resolved = haven::diagnosis::resolve_results(*parsed, model());
  if (resolved && resolved->size() != model().tests.size()) std::abort();
  return 0;
}
