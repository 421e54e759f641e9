// fuzz-depends: monitor fml core
// The trace CSV reader on arbitrary bytes, with and without declared types: a trace or located
// errors, never a crash.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string_view>

#include "haven/monitor/trace.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto plain = haven::monitor::parse_trace_csv(text, "fuzz.csv");
  if (!plain && plain.error().details.items().empty()) __builtin_trap();
  static const std::map<std::string, haven::monitor::SignalType> kTypes = {
      {"a", haven::monitor::SignalType::boolean},
      {"n", haven::monitor::SignalType::integer},
      {"x", haven::monitor::SignalType::real}};
  auto typed = haven::monitor::parse_trace_csv(text, "fuzz.csv", &kTypes);
  if (typed) {
    for (const auto& row : typed->rows)
      if (row.cells.size() != typed->columns.size()) __builtin_trap();
  }
  return 0;
}
