#pragma once
// Terrain: flat by default, or SRTM `.hgt` tiles (formats.md §6) — raw big-endian int16 metres
// above the EGM96 geoid (≈ AMSL), 1201² (3″) or 3601² (1″) samples, row 0 at the north edge,
// void = −32768, named after the south-west corner (N37W123.hgt covers 37–38°N, 123–122°W).
// Elevations are interpolated bilinearly; where no tile covers a point, or a sample around it is
// void, the flat elevation is used.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/core/geodesy.hpp"

namespace haven::world {

inline constexpr std::int16_t kSrtmVoid = -32768;

struct SrtmTile {
  int sw_lat_deg = 0;        // south edge
  int sw_lon_deg = 0;        // west edge
  int samples_per_side = 0;  // 1201 or 3601
  // Row-major, row 0 = north edge, columns west → east; shared because tiles are large.
  std::shared_ptr<const std::vector<std::int16_t>> heights_m;
  std::string name() const;  // "N37W123"
  bool covers(core::LatLon p) const;
  friend bool operator==(const SrtmTile& a, const SrtmTile& b);
};

// The tile's corner from its file name ("N37W123.hgt", any folder, case-insensitive).
std::optional<std::pair<int, int>> parse_srtm_name(std::string_view file_name);

// Parses a tile's bytes; the size decides the resolution. `file_name` names the corner.
core::Result<SrtmTile> parse_srtm_hgt(std::string_view file_name, std::span<const std::byte> bytes);
// The bytes of a tile (for tests and the database).
std::vector<std::byte> encode_srtm_hgt(const SrtmTile& tile);

struct TerrainData {
  double flat_elevation_amsl_m = 0.0;
  std::vector<SrtmTile> tiles;
};

class Terrain {
 public:
  Terrain() = default;
  explicit Terrain(TerrainData data) : data_(std::move(data)) {}
  const TerrainData& data() const { return data_; }
  bool flat() const { return data_.tiles.empty(); }
  double elevation_amsl_m(core::LatLon p) const;
  // The finest sample spacing among the tiles, in metres (kInf-like 1e9 when flat).
  double resolution_m() const;

 private:
  TerrainData data_;
};

}  // namespace haven::world
