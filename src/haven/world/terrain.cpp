#include "haven/world/terrain.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

namespace haven::world {

std::string SrtmTile::name() const {
  return fmt::format("{}{:02}{}{:03}", sw_lat_deg < 0 ? 'S' : 'N', std::abs(sw_lat_deg),
                     sw_lon_deg < 0 ? 'W' : 'E', std::abs(sw_lon_deg));
}

bool SrtmTile::covers(core::LatLon p) const {
  return p.lat_deg >= sw_lat_deg && p.lat_deg <= sw_lat_deg + 1 && p.lon_deg >= sw_lon_deg &&
         p.lon_deg <= sw_lon_deg + 1;
}

bool operator==(const SrtmTile& a, const SrtmTile& b) {
  if (a.sw_lat_deg != b.sw_lat_deg || a.sw_lon_deg != b.sw_lon_deg ||
      a.samples_per_side != b.samples_per_side)
    return false;
  if (a.heights_m == b.heights_m) return true;
  if (!a.heights_m || !b.heights_m) return false;
  return *a.heights_m == *b.heights_m;
}

std::optional<std::pair<int, int>> parse_srtm_name(std::string_view file_name) {
  const auto slash = file_name.find_last_of("/\\");
  if (slash != std::string_view::npos) file_name.remove_prefix(slash + 1);
  if (file_name.size() < 7) return std::nullopt;
  auto upper = [](char c) {
    return static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  };
  auto digits = [&](std::size_t at, std::size_t n) -> std::optional<int> {
    int v = 0;
    for (std::size_t i = at; i < at + n; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(file_name[i]))) return std::nullopt;
      v = v * 10 + (file_name[i] - '0');
    }
    return v;
  };
  const char ns = upper(file_name[0]);
  const char ew = upper(file_name[3]);
  if ((ns != 'N' && ns != 'S') || (ew != 'E' && ew != 'W')) return std::nullopt;
  const auto lat = digits(1, 2);
  const auto lon = digits(4, 3);
  if (!lat || !lon || *lat > 89 || *lon > 180) return std::nullopt;
  if (file_name.size() > 7 && file_name[7] != '.') return std::nullopt;
  return std::pair<int, int>{ns == 'S' ? -*lat : *lat, ew == 'W' ? -*lon : *lon};
}

core::Result<SrtmTile> parse_srtm_hgt(std::string_view file_name,
                                      std::span<const std::byte> bytes) {
  const auto corner = parse_srtm_name(file_name);
  if (!corner) {
    return core::fail(core::ErrorKind::parse,
                      fmt::format("{}: an SRTM tile must be named after its south-west corner, "
                                  "e.g. N37W123.hgt",
                                  file_name));
  }
  int n = 0;
  if (bytes.size() == 1201u * 1201u * 2u)
    n = 1201;
  else if (bytes.size() == 3601u * 3601u * 2u)
    n = 3601;
  else {
    return core::fail(core::ErrorKind::parse,
                      fmt::format("{}: {} bytes; an SRTM tile has 2,884,802 (3″, 1201²) or "
                                  "25,934,402 (1″, 3601²)",
                                  file_name, bytes.size()));
  }
  auto heights = std::make_shared<std::vector<std::int16_t>>(static_cast<std::size_t>(n) * n);
  for (std::size_t i = 0; i < heights->size(); ++i) {
    const auto hi = static_cast<std::uint16_t>(bytes[2 * i]);
    const auto lo = static_cast<std::uint16_t>(bytes[2 * i + 1]);
    (*heights)[i] = static_cast<std::int16_t>(static_cast<std::uint16_t>((hi << 8) | lo));
  }
  SrtmTile tile;
  tile.sw_lat_deg = corner->first;
  tile.sw_lon_deg = corner->second;
  tile.samples_per_side = n;
  tile.heights_m = std::move(heights);
  return tile;
}

std::vector<std::byte> encode_srtm_hgt(const SrtmTile& tile) {
  std::vector<std::byte> out;
  if (!tile.heights_m) return out;
  out.reserve(tile.heights_m->size() * 2);
  for (std::int16_t h : *tile.heights_m) {
    const auto u = static_cast<std::uint16_t>(h);
    out.push_back(static_cast<std::byte>(u >> 8));
    out.push_back(static_cast<std::byte>(u & 0xFF));
  }
  return out;
}

double Terrain::elevation_amsl_m(core::LatLon p) const {
  for (const SrtmTile& t : data_.tiles) {
    if (!t.covers(p) || !t.heights_m) continue;
    const int n = t.samples_per_side;
    // Row 0 is the north edge: lat = sw + 1 − r/(n−1); col: lon = sw + c/(n−1).
    const double r = (t.sw_lat_deg + 1 - p.lat_deg) * (n - 1);
    const double c = (p.lon_deg - t.sw_lon_deg) * (n - 1);
    const int r0 = std::clamp(static_cast<int>(std::floor(r)), 0, n - 2);
    const int c0 = std::clamp(static_cast<int>(std::floor(c)), 0, n - 2);
    const double fr = std::clamp(r - r0, 0.0, 1.0);
    const double fc = std::clamp(c - c0, 0.0, 1.0);
    const auto at = [&](int rr, int cc) {
      return (*t.heights_m)[static_cast<std::size_t>(rr) * n + cc];
    };
    const std::int16_t h00 = at(r0, c0), h01 = at(r0, c0 + 1), h10 = at(r0 + 1, c0),
                       h11 = at(r0 + 1, c0 + 1);
    if (h00 == kSrtmVoid || h01 == kSrtmVoid || h10 == kSrtmVoid || h11 == kSrtmVoid) continue;
    const double top = h00 + (h01 - h00) * fc;
    const double bottom = h10 + (h11 - h10) * fc;
    return top + (bottom - top) * fr;
  }
  return data_.flat_elevation_amsl_m;
}

double Terrain::resolution_m() const {
  double best = 1e9;
  for (const SrtmTile& t : data_.tiles) {
    if (t.samples_per_side > 1) best = std::min(best, 111'000.0 / (t.samples_per_side - 1));
  }
  return best;
}

}  // namespace haven::world
