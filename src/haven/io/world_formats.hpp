#pragma once
// The world's file formats at haven's edges (formats.md §1, 2, 4, 5, 6; docs/formats/):
//   read:  QGroundControl `.plan`, "QGC WPL 110", GeoJSON FeatureCollection (haven properties),
//          ASTM F3548 operational intents or bare Volume4D lists, SRTM `.hgt` tiles
//   write: the world as GeoJSON, a flight plan as `.plan` and as WPL 110
// Readers give `world::WorldData` (not yet built: call World::build, or merge first) and report
// every problem they can find with file, line and column (ErrorKind::parse). They tolerate
// unknown keys and either polygon winding. Writers are deterministic (same world, same bytes)
// and strict (a `.plan` carries every key QGroundControl's loader requires).
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "haven/core/error.hpp"
#include "haven/world/world.hpp"

namespace haven::io {

enum class SourceKind { qgc_plan, wpl, geojson, f3548, srtm, sqlite };

// "plan", "wpl", "geojson", "f3548", "srtm", "sqlite".
std::string_view to_string(SourceKind kind);
std::optional<SourceKind> parse_source_kind(std::string_view text);

// By content (and, for SRTM and SQLite, which are binary, by size/name and magic bytes).
core::Result<SourceKind> detect_kind(const std::filesystem::path& path, std::string_view content);

core::Result<world::WorldData> read_qgc_plan(std::string_view text, const std::string& file);
core::Result<world::WorldData> read_wpl(std::string_view text, const std::string& file);
core::Result<world::WorldData> read_geojson(std::string_view text, const std::string& file);
core::Result<world::WorldData> read_f3548(std::string_view text, const std::string& file);
core::Result<world::WorldData> read_srtm(std::span<const std::byte> bytes, const std::string& file);

// Reads one source file (not a database) of the given kind, or detected by content.
core::Result<world::WorldData> read_world_file(const std::filesystem::path& path,
                                               std::optional<SourceKind> kind = std::nullopt);

// An on-board database: named `.sqlite`, `.sqlite3` or `.db`, or starting with SQLite's magic
// header (only the first 16 bytes are read).
bool is_database_file(const std::filesystem::path& path);
// One world source: a database (told by is_database_file, unless `kind` names a file format) or
// a source file as read_world_file.
core::Result<world::WorldData> read_world_source(const std::filesystem::path& path,
                                                 std::optional<SourceKind> kind = std::nullopt);

// The whole world (settings, named waypoints, plans, sites, volumes, fences, obstacles; not the
// terrain tiles) as one GeoJSON FeatureCollection that read_geojson reads back to the same world.
std::string write_geojson(const world::World& world);
// A flight plan as a QGC `.plan` (with the world's fences as geoFence and its landing sites as
// rallyPoints), and as WPL 110 (positions and commands only). Fails when a height cannot be
// expressed in a MAVLink frame.
core::Result<std::string> write_qgc_plan(const world::World& world, const world::FlightPlan& plan);
core::Result<std::string> write_wpl(const world::World& world, const world::FlightPlan& plan);

}  // namespace haven::io
