#pragma once
// The on-board world database (the paper's "on-board data base", Section 6): SQLite, a file or
// ":memory:". Schema versioned with `PRAGMA user_version` and upgraded in place by ordered
// migrations when opened; SQLite R*Tree tables index the lat/lon boxes of volumes, fences,
// obstacles and landing sites. docs/formats/world-db.md describes the tables.
//
// Contract:
// - `import` is ONE transaction: the stored world plus the new data must build (World::build)
//   or nothing is written. Entities whose key (waypoint and plan name, site/volume/fence/obstacle
//   id, terrain tile corner) is already stored are replaced; settings that are set override.
// - `read` gives the stored WorldData in insertion order, so a reopened file gives the same world.
// - `load` = read + World::build: the explicit, single step from disk to the planner's world.
// Not thread-safe (one connection); I/O lives here and nowhere else in the world module.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/world/world.hpp"

struct sqlite3;

namespace haven::world {

class Database {
 public:
  static constexpr int kSchemaVersion = 2;

  // Opens (creating if needed) and migrates to kSchemaVersion. `path` ":memory:" is in memory.
  static core::Result<Database> open(const std::filesystem::path& path);
  // For tests of the migrations: opens and migrates only up to `version` (≤ kSchemaVersion).
  static core::Result<Database> open_at_version(const std::filesystem::path& path, int version);

  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  ~Database();

  int schema_version() const;
  core::Result<void> migrate(int to_version);

  core::Result<void> import(const WorldData& data);
  core::Result<WorldData> read() const;
  core::Result<World> load() const;
  core::Result<void> clear();

  // Name → waypoint resolution straight from the database.
  core::Result<std::optional<NamedWaypoint>> find_waypoint(std::string_view name) const;
  // Ids of the volumes whose lat/lon box meets the box, through the R*Tree (for tools that do not
  // load the whole world).
  core::Result<std::vector<std::string>> volume_ids_in_box(core::LatLon south_west,
                                                           core::LatLon north_east) const;

 private:
  explicit Database(sqlite3* db) : db_(db) {}
  sqlite3* db_ = nullptr;
};

}  // namespace haven::world
