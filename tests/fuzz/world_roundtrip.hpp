#pragma once
// The shared check of the world-format fuzz targets: whatever a reader accepts either builds or
// is rejected with located errors, and a built world exports to GeoJSON that reads back, and to
// .plan / WPL without crashing.
#include <string_view>

#include "haven/io/world_formats.hpp"

namespace haven::fuzz {

template <typename Reader>
int check_world_reader(std::string_view text, Reader read_format, const char* file) {
  auto read = read_format(text, file);
  if (!read) return 0;
  auto world = world::World::build(std::move(*read));
  if (!world) return 0;
  const std::string geojson = io::write_geojson(*world);
  if (!io::read_geojson(geojson, "out.geojson")) __builtin_trap();
  for (const auto& plan : world->plans()) {
    (void)io::write_qgc_plan(*world, plan);
    (void)io::write_wpl(*world, plan);
  }
  return 0;
}

}  // namespace haven::fuzz
