// fuzz-depends: io world core
// Any bytes: the reader returns a world or located errors, never crashes; a world it returns
// either builds or is rejected with located errors, and a built world exports and reads back.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tests/fuzz/world_roundtrip.hpp"

#include "haven/io/world_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  return haven::fuzz::check_world_reader(
      text, [](std::string_view t, const char* file) { return haven::io::read_wpl(t, file); },
      "x.waypoints");
}
