// fuzz-depends: planning
// fuzz-seeds: tests/fuzz/corpus/plan_json
// The plan JSON reader of `haven validate` (docs/formats/plan-json.md): any bytes give a plan
// or diagnostics, never a crash or an exception. (A null number reads as NaN on purpose: the
// validator's `timeline` rule then rejects the plan, so finiteness is not the reader's promise.)
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/planning/output.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto p = haven::planning::parse_plan_json(text, "fuzz.json", nullptr);
  if (!p && p.error().message.empty()) {
    std::abort();
  }
  return 0;
}
