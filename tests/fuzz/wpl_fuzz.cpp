// fuzz-depends: io world core
// Any bytes: the reader returns a world or located errors, never crashes; a world it returns
// either builds or is rejected with located errors, and a built world exports and reads back.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "haven/io/world_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto read = haven::io::read_wpl(text, "x.waypoints");
  if (!read) return 0;
  auto world = haven::world::World::build(std::move(*read));
  if (!world) return 0;
  const std::string geojson = haven::io::write_geojson(*world);
  if (!haven::io::read_geojson(geojson, "out.geojson")) __builtin_trap();
  for (const auto& plan : world->plans()) {
    (void)haven::io::write_qgc_plan(*world, plan);
    (void)haven::io::write_wpl(*world, plan);
  }
  return 0;
}
