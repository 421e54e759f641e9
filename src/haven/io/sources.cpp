// Which format a source file is, and reading one file into WorldData.
#include <cstdio>

#include <fmt/format.h>

#include "haven/core/file.hpp"
#include "haven/core/located_json.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/world/db.hpp"

namespace haven::io {

std::string_view to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::qgc_plan: return "plan";
    case SourceKind::wpl: return "wpl";
    case SourceKind::geojson: return "geojson";
    case SourceKind::f3548: return "f3548";
    case SourceKind::srtm: return "srtm";
    case SourceKind::sqlite: return "sqlite";
  }
  return "plan";
}

std::optional<SourceKind> parse_source_kind(std::string_view text) {
  if (text == "plan" || text == "qgc" || text == "qgc_plan") return SourceKind::qgc_plan;
  if (text == "wpl" || text == "waypoints") return SourceKind::wpl;
  if (text == "geojson") return SourceKind::geojson;
  if (text == "f3548" || text == "astm" || text == "utm") return SourceKind::f3548;
  if (text == "srtm" || text == "hgt") return SourceKind::srtm;
  if (text == "sqlite" || text == "db") return SourceKind::sqlite;
  return std::nullopt;
}

namespace {
constexpr std::string_view kSqliteMagic("SQLite format 3\0", 16);
}  // namespace

core::Result<SourceKind> detect_kind(const std::filesystem::path& path, std::string_view content) {
  const std::string file = path.string();
  if (content.substr(0, kSqliteMagic.size()) == kSqliteMagic) return SourceKind::sqlite;
  if ((content.size() == 1201u * 1201u * 2u || content.size() == 3601u * 3601u * 2u) &&
      world::parse_srtm_name(path.filename().string())) {
    return SourceKind::srtm;
  }
  std::string_view trimmed = content;
  if (trimmed.substr(0, 3) == "\xEF\xBB\xBF") trimmed.remove_prefix(3);
  if (trimmed.substr(0, 8) == "QGC WPL ") return SourceKind::wpl;
  const auto first = trimmed.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && (trimmed[first] == '{' || trimmed[first] == '[')) {
    auto root = core::parse_located_json(trimmed, file);
    if (!root) return std::unexpected(root.error());
    const core::JsonValue* v = &*root;
    if (v->is_array() && !v->items.empty()) v = &v->items.front();
    if (v->is_object()) {
      const core::JsonValue* type = v->find("type");
      const core::JsonValue* file_type = v->find("fileType");
      if (file_type && file_type->is_string() && file_type->string == "Plan")
        return SourceKind::qgc_plan;
      if (type && type->is_string() &&
          (type->string == "FeatureCollection" || type->string == "Feature")) {
        return SourceKind::geojson;
      }
      if (v->find("operational_intent") || v->find("reference") || v->find("volumes") ||
          v->find("volume")) {
        return SourceKind::f3548;
      }
    }
  }
  return core::fail(core::ErrorKind::parse,
                    fmt::format("{}: cannot tell the format from the content", file), [&] {
                      core::Diagnostics d;
                      d.error({file, 1, 1},
                              "not a QGC .plan, QGC WPL 110, GeoJSON, ASTM F3548, "
                              "SRTM .hgt or SQLite file",
                              "name the format with --as plan|wpl|geojson|f3548|srtm");
                      return d;
                    }());
}

core::Result<world::WorldData> read_srtm(std::span<const std::byte> bytes,
                                         const std::string& file) {
  auto tile = world::parse_srtm_hgt(file, bytes);
  if (!tile) return std::unexpected(tile.error());
  world::WorldData out;
  out.terrain.tiles.push_back(std::move(*tile));
  return out;
}

core::Result<world::WorldData> read_world_file(const std::filesystem::path& path,
                                               std::optional<SourceKind> kind) {
  auto content = core::read_text_file(path);
  if (!content) return std::unexpected(content.error());
  const std::string file = path.string();
  if (!kind) {
    auto k = detect_kind(path, *content);
    if (!k) return std::unexpected(k.error());
    kind = *k;
  }
  switch (*kind) {
    case SourceKind::qgc_plan: return read_qgc_plan(*content, file);
    case SourceKind::wpl: return read_wpl(*content, file);
    case SourceKind::geojson: return read_geojson(*content, file);
    case SourceKind::f3548: return read_f3548(*content, file);
    case SourceKind::srtm:
      return read_srtm(std::as_bytes(std::span(content->data(), content->size())), file);
    case SourceKind::sqlite:
      return core::fail(core::ErrorKind::usage,
                        fmt::format("{}: is a database, not a source file", file));
  }
  return core::fail(core::ErrorKind::internal, "unknown source kind");
}

bool is_database_file(const std::filesystem::path& path) {
  const auto ext = path.extension().string();
  if (ext == ".sqlite" || ext == ".sqlite3" || ext == ".db") return true;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[16] = {};
  const std::size_t n = std::fread(magic, 1, sizeof magic, f);
  std::fclose(f);
  return std::string_view(magic, n) == kSqliteMagic;
}

core::Result<world::WorldData> read_world_source(const std::filesystem::path& path,
                                                 std::optional<SourceKind> kind) {
  if (kind ? *kind == SourceKind::sqlite : is_database_file(path)) {
    auto db = world::Database::open(path);
    if (!db) return std::unexpected(db.error());
    return db->read();
  }
  return read_world_file(path, kind);
}

}  // namespace haven::io
