// fuzz-depends: io world core
// Any bytes and any name: a tile or an error, never a crash. The fuzzer's inputs are short, so
// the input is also replicated to a full 3″ tile to reach the sample decoder and the terrain.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "haven/io/world_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  // First bytes as a file name.
  const std::size_t name_len = size < 12 ? size : 12;
  const std::string name(reinterpret_cast<const char*>(data), name_len);
  (void)haven::io::read_srtm(bytes, name);
  if (size == 0) return 0;
  std::vector<std::byte> tile(1201u * 1201u * 2u);
  for (std::size_t i = 0; i < tile.size(); ++i) tile[i] = bytes[i % size];
  auto d = haven::io::read_srtm(tile, "N37W123.hgt");
  if (!d) __builtin_trap();
  haven::world::Terrain terrain(d->terrain);
  for (std::size_t i = 0; i + 1 < size && i < 64; i += 2) {
    const double lat = 37.0 + data[i] / 255.0;
    const double lon = -123.0 + data[i + 1] / 255.0;
    (void)terrain.elevation_amsl_m({lat, lon});
  }
  return 0;
}
