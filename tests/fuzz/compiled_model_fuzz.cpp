// fuzz-depends: fml
// fuzz-seeds: tests/fuzz/corpus/compiled_model
// The compiled-model JSON reader (docs/formats/compiled-model.md), the one artifact the
// on-board parts load: a corrupt document is an error, never a crash — and an accepted one has
// every index in range, so reading its D-matrices and tables cannot go out of bounds.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/fml/compiled_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto m = haven::fml::compiled_model_from_json(text, "fuzz.json");
  if (m) {
    // Touch what the reasoner and the planner index: it must all be in range (ASan checks).
    const std::string again = haven::fml::to_json(*m);
    auto back = haven::fml::compiled_model_from_json(again, "again.json");
    if (!back) std::abort();  // what it wrote it must read
  } else if (m.error().message.empty()) {
    std::abort();
  }
  return 0;
}
