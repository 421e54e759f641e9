#include "haven/world/db.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <set>

#include <fmt/format.h>
#include <sqlite3.h>

namespace haven::world {

namespace {

// Migration i (0-based) takes the schema from version i to i + 1. Never edit a released
// migration; append a new one.
constexpr const char* kMigrations[] = {
    // 1: the tables.
    R"sql(
CREATE TABLE settings (key TEXT PRIMARY KEY, value REAL);
CREATE TABLE settings_text (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE waypoints (
  name TEXT NOT NULL UNIQUE, lat REAL NOT NULL, lon REAL NOT NULL,
  alt_m REAL NOT NULL, alt_ref TEXT NOT NULL);
CREATE TABLE plans (
  name TEXT NOT NULL UNIQUE, cruise_speed_mps REAL NOT NULL, allow_shortcuts INTEGER NOT NULL,
  survey_functions TEXT NOT NULL, home_lat REAL, home_lon REAL, home_amsl_m REAL);
CREATE TABLE plan_waypoints (
  plan TEXT NOT NULL REFERENCES plans(name) ON DELETE CASCADE, seq INTEGER NOT NULL,
  name TEXT NOT NULL, by_name INTEGER NOT NULL, lat REAL NOT NULL, lon REAL NOT NULL,
  alt_m REAL NOT NULL, alt_ref TEXT NOT NULL, speed_mps REAL NOT NULL, tags TEXT NOT NULL,
  value REAL NOT NULL, command INTEGER NOT NULL, hold_s REAL NOT NULL, PRIMARY KEY (plan, seq));
CREATE TABLE sites (
  id TEXT NOT NULL UNIQUE, name TEXT NOT NULL, kind TEXT NOT NULL, lat REAL NOT NULL,
  lon REAL NOT NULL, elevation_amsl_m REAL, open INTEGER NOT NULL);
CREATE TABLE site_route_points (
  site TEXT NOT NULL REFERENCES sites(id) ON DELETE CASCADE, route INTEGER NOT NULL,
  route_name TEXT NOT NULL, seq INTEGER NOT NULL, lat REAL NOT NULL, lon REAL NOT NULL,
  alt_m REAL NOT NULL, alt_ref TEXT NOT NULL, PRIMARY KEY (site, route, seq));
CREATE TABLE volumes (
  id TEXT NOT NULL UNIQUE, name TEXT NOT NULL, kind TEXT NOT NULL, owner TEXT NOT NULL,
  shape TEXT NOT NULL, ring BLOB, center_lat REAL, center_lon REAL, radius_m REAL,
  lower_m REAL, lower_ref TEXT NOT NULL, upper_m REAL, upper_ref TEXT NOT NULL,
  t_start REAL, t_end REAL,
  min_lat REAL NOT NULL, max_lat REAL NOT NULL, min_lon REAL NOT NULL, max_lon REAL NOT NULL);
CREATE TABLE fences (
  id TEXT NOT NULL UNIQUE, name TEXT NOT NULL, inclusion INTEGER NOT NULL,
  requires_function TEXT NOT NULL, shape TEXT NOT NULL, ring BLOB, center_lat REAL,
  center_lon REAL, radius_m REAL, lower_m REAL, lower_ref TEXT NOT NULL, upper_m REAL,
  upper_ref TEXT NOT NULL,
  min_lat REAL NOT NULL, max_lat REAL NOT NULL, min_lon REAL NOT NULL, max_lon REAL NOT NULL);
CREATE TABLE obstacles (
  id TEXT NOT NULL UNIQUE, name TEXT NOT NULL, shape TEXT NOT NULL, ring BLOB, center_lat REAL,
  center_lon REAL, radius_m REAL, top_m REAL NOT NULL, top_ref TEXT NOT NULL,
  min_lat REAL NOT NULL, max_lat REAL NOT NULL, min_lon REAL NOT NULL, max_lon REAL NOT NULL);
CREATE TABLE terrain_tiles (
  sw_lat INTEGER NOT NULL, sw_lon INTEGER NOT NULL, samples INTEGER NOT NULL, heights BLOB NOT NULL,
  PRIMARY KEY (sw_lat, sw_lon));
)sql",
    // 2: R*Tree indexes over the lat/lon boxes, filled from the rows already stored.
    R"sql(
CREATE VIRTUAL TABLE volumes_rtree USING rtree(id, min_lat, max_lat, min_lon, max_lon);
CREATE VIRTUAL TABLE fences_rtree USING rtree(id, min_lat, max_lat, min_lon, max_lon);
CREATE VIRTUAL TABLE obstacles_rtree USING rtree(id, min_lat, max_lat, min_lon, max_lon);
CREATE VIRTUAL TABLE sites_rtree USING rtree(id, min_lat, max_lat, min_lon, max_lon);
INSERT INTO volumes_rtree SELECT rowid, min_lat, max_lat, min_lon, max_lon FROM volumes;
INSERT INTO fences_rtree SELECT rowid, min_lat, max_lat, min_lon, max_lon FROM fences;
INSERT INTO obstacles_rtree SELECT rowid, min_lat, max_lat, min_lon, max_lon FROM obstacles;
INSERT INTO sites_rtree SELECT rowid, lat, lat, lon, lon FROM sites;
CREATE TRIGGER volumes_rtree_delete AFTER DELETE ON volumes
  BEGIN DELETE FROM volumes_rtree WHERE id = old.rowid; END;
CREATE TRIGGER fences_rtree_delete AFTER DELETE ON fences
  BEGIN DELETE FROM fences_rtree WHERE id = old.rowid; END;
CREATE TRIGGER obstacles_rtree_delete AFTER DELETE ON obstacles
  BEGIN DELETE FROM obstacles_rtree WHERE id = old.rowid; END;
CREATE TRIGGER sites_rtree_delete AFTER DELETE ON sites
  BEGIN DELETE FROM sites_rtree WHERE id = old.rowid; END;
)sql",
};
static_assert(std::size(kMigrations) == Database::kSchemaVersion);

core::Error db_error(sqlite3* db, std::string_view what) {
  return core::Error{core::ErrorKind::unreadable,
                     fmt::format("world database: {}: {}", what, db ? sqlite3_errmsg(db) : "?"),
                     {}};
}

// A prepared statement; binds by position from 1.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) s_ = nullptr;
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return s_ != nullptr; }
  Stmt& text(int i, std::string_view v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& real(int i, double v) {
    if (std::isfinite(v))
      sqlite3_bind_double(s_, i, v);
    else
      sqlite3_bind_null(s_, i);  // ±infinity (an open bound) is stored as NULL
    return *this;
  }
  Stmt& opt(int i, std::optional<double> v) {
    if (v)
      real(i, *v);
    else
      sqlite3_bind_null(s_, i);
    return *this;
  }
  Stmt& integer(int i, long long v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& blob(int i, const void* data, std::size_t n) {
    if (n == 0)
      sqlite3_bind_null(s_, i);
    else
      sqlite3_bind_blob64(s_, i, data, n, SQLITE_TRANSIENT);
    return *this;
  }
  // Runs an insert/update; resets for the next use.
  bool run() {
    const int rc = sqlite3_step(s_);
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
    return rc == SQLITE_DONE;
  }
  bool row() { return sqlite3_step(s_) == SQLITE_ROW; }
  std::string col_text(int i) const {
    const unsigned char* t = sqlite3_column_text(s_, i);
    return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(s_, i)) : "";
  }
  bool col_null(int i) const { return sqlite3_column_type(s_, i) == SQLITE_NULL; }
  double col_real(int i, double if_null = 0.0) const {
    return col_null(i) ? if_null : sqlite3_column_double(s_, i);
  }
  std::optional<double> col_opt(int i) const {
    if (col_null(i)) return std::nullopt;
    return sqlite3_column_double(s_, i);
  }
  long long col_int(int i) const { return sqlite3_column_int64(s_, i); }
  std::vector<double> col_doubles(int i) const {
    const void* p = sqlite3_column_blob(s_, i);
    const int n = sqlite3_column_bytes(s_, i);
    std::vector<double> out(static_cast<std::size_t>(n) / sizeof(double));
    if (p && !out.empty()) std::memcpy(out.data(), p, out.size() * sizeof(double));
    return out;
  }
  const void* col_blob(int i, int& n) const {
    n = sqlite3_column_bytes(s_, i);
    return sqlite3_column_blob(s_, i);
  }

 private:
  sqlite3_stmt* s_ = nullptr;
};

bool exec(sqlite3* db, const char* sql) {
  return sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK;
}

std::string ref_text(core::AltitudeReference r) { return std::string(core::to_string(r)); }
core::AltitudeReference ref_of(const std::string& s) {
  return core::parse_altitude_reference(s).value_or(core::AltitudeReference::amsl);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) {
    if (!out.empty()) out += '\n';
    out += s;
  }
  return out;
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  if (s.empty()) return out;
  std::size_t start = 0;
  while (true) {
    const auto nl = s.find('\n', start);
    out.push_back(s.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return out;
}

struct LatLonBox {
  double min_lat = 90, max_lat = -90, min_lon = 180, max_lon = -180;
};

LatLonBox box_of(const Footprint& f) {
  LatLonBox b;
  auto add = [&](core::LatLon p) {
    b.min_lat = std::min(b.min_lat, p.lat_deg);
    b.max_lat = std::max(b.max_lat, p.lat_deg);
    b.min_lon = std::min(b.min_lon, p.lon_deg);
    b.max_lon = std::max(b.max_lon, p.lon_deg);
  };
  if (f.shape == Shape::circle) {
    for (double bearing : {0.0, 90.0, 180.0, 270.0}) {
      add(core::geodesic_destination(f.center, bearing, f.radius_m));
    }
  } else {
    for (const auto& p : f.ring) add(p);
  }
  return b;
}

// Binds shape, ring, center_lat, center_lon, radius_m at `first`..first+4.
void bind_footprint(Stmt& s, int first, const Footprint& f) {
  s.text(first, f.shape == Shape::circle ? "circle" : "polygon");
  std::vector<double> ring;
  for (const auto& p : f.ring) {
    ring.push_back(p.lat_deg);
    ring.push_back(p.lon_deg);
  }
  s.blob(first + 1, ring.data(), ring.size() * sizeof(double));
  if (f.shape == Shape::circle) {
    s.real(first + 2, f.center.lat_deg)
        .real(first + 3, f.center.lon_deg)
        .real(first + 4, f.radius_m);
  } else {
    s.opt(first + 2, std::nullopt).opt(first + 3, std::nullopt).opt(first + 4, std::nullopt);
  }
}

Footprint footprint_of(const Stmt& s, int first) {
  Footprint f;
  f.shape = s.col_text(first) == "circle" ? Shape::circle : Shape::polygon;
  const auto ring = s.col_doubles(first + 1);
  for (std::size_t i = 0; i + 1 < ring.size(); i += 2) f.ring.push_back({ring[i], ring[i + 1]});
  if (f.shape == Shape::circle) {
    f.center = {s.col_real(first + 2), s.col_real(first + 3)};
    f.radius_m = s.col_real(first + 4);
  }
  return f;
}

void bind_box(Stmt& s, int first, const LatLonBox& b) {
  s.real(first, b.min_lat)
      .real(first + 1, b.max_lat)
      .real(first + 2, b.min_lon)
      .real(first + 3, b.max_lon);
}

// `into` with every entity of `more` replacing the stored one of the same key.
template <typename T, typename Key>
void replace_by_key(std::vector<T>& into, const std::vector<T>& more, Key key) {
  std::set<std::string> keys;
  for (const auto& m : more) keys.insert(key(m));
  std::erase_if(into, [&](const T& t) { return keys.count(key(t)) > 0; });
  into.insert(into.end(), more.begin(), more.end());
}

class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db), ok_(exec(db, "BEGIN IMMEDIATE")) {}
  ~Transaction() {
    if (ok_ && !done_) exec(db_, "ROLLBACK");
  }
  bool ok() const { return ok_; }
  bool commit() {
    done_ = exec(db_, "COMMIT");
    return done_;
  }

 private:
  sqlite3* db_;
  bool ok_;
  bool done_ = false;
};

}  // namespace

Database::Database(Database&& other) noexcept : db_(std::exchange(other.db_, nullptr)) {}
Database& Database::operator=(Database&& other) noexcept {
  if (this != &other) {
    sqlite3_close(db_);
    db_ = std::exchange(other.db_, nullptr);
  }
  return *this;
}
Database::~Database() { sqlite3_close(db_); }

core::Result<Database> Database::open(const std::filesystem::path& path) {
  return open_at_version(path, kSchemaVersion);
}

core::Result<Database> Database::open_at_version(const std::filesystem::path& path, int version) {
  sqlite3* raw = nullptr;
  const int rc =
      sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  Database db(raw);
  if (rc != SQLITE_OK) {
    return std::unexpected(db_error(raw, fmt::format("cannot open {}", path.string())));
  }
  sqlite3_busy_timeout(raw, 2000);
  if (!exec(raw, "PRAGMA foreign_keys = ON")) {
    return std::unexpected(db_error(raw, fmt::format("{} is not a database", path.string())));
  }
  // Reading the header also tells whether this is an SQLite file at all.
  Stmt probe(raw, "SELECT count(*) FROM sqlite_master");
  if (!probe.ok() || !probe.row()) {
    return std::unexpected(db_error(raw, fmt::format("{} is not a world database", path.string())));
  }
  const int have = db.schema_version();
  if (have > kSchemaVersion) {
    return core::fail(core::ErrorKind::unreadable,
                      fmt::format("{}: schema version {} is newer than this haven knows ({})",
                                  path.string(), have, kSchemaVersion));
  }
  if (auto m = db.migrate(version); !m) return std::unexpected(m.error());
  return db;
}

int Database::schema_version() const {
  Stmt s(db_, "PRAGMA user_version");
  if (!s.ok() || !s.row()) return -1;
  return static_cast<int>(s.col_int(0));
}

core::Result<void> Database::migrate(int to_version) {
  int have = schema_version();
  while (have < to_version) {
    Transaction tx(db_);
    if (!tx.ok()) return std::unexpected(db_error(db_, "cannot start a migration"));
    if (!exec(db_, kMigrations[have])) {
      return std::unexpected(
          db_error(db_, fmt::format("migration to version {} failed", have + 1)));
    }
    if (!exec(db_, fmt::format("PRAGMA user_version = {}", have + 1).c_str()) || !tx.commit()) {
      return std::unexpected(db_error(db_, "cannot record the schema version"));
    }
    ++have;
  }
  return {};
}

core::Result<void> Database::clear() {
  Transaction tx(db_);
  for (const char* t :
       {"settings", "settings_text", "waypoints", "plan_waypoints", "plans", "site_route_points",
        "sites", "volumes", "fences", "obstacles", "terrain_tiles"}) {
    if (!exec(db_, fmt::format("DELETE FROM {}", t).c_str())) {
      return std::unexpected(db_error(db_, "cannot clear"));
    }
  }
  if (!tx.commit()) return std::unexpected(db_error(db_, "cannot clear"));
  return {};
}

core::Result<void> Database::import(const WorldData& more) {
  Transaction tx(db_);
  if (!tx.ok()) return std::unexpected(db_error(db_, "cannot start the import"));
  auto stored = read();
  if (!stored) return std::unexpected(stored.error());
  // The world after the import must build; check before writing anything.
  WorldData combined = *stored;
  {
    WorldData settings_only = more;
    settings_only.waypoints.clear();
    settings_only.plans.clear();
    settings_only.sites.clear();
    settings_only.volumes.clear();
    settings_only.fences.clear();
    settings_only.obstacles.clear();
    settings_only.terrain.tiles.clear();
    merge(combined, std::move(settings_only));
  }
  replace_by_key(combined.waypoints, more.waypoints, [](const NamedWaypoint& w) { return w.name; });
  replace_by_key(combined.plans, more.plans, [](const FlightPlan& p) { return p.name; });
  replace_by_key(combined.sites, more.sites, [](const LandingSite& s) { return s.id; });
  replace_by_key(combined.volumes, more.volumes, [](const AirspaceVolume& v) { return v.id; });
  replace_by_key(combined.fences, more.fences, [](const Geofence& f) { return f.id; });
  replace_by_key(combined.obstacles, more.obstacles, [](const Obstacle& o) { return o.id; });
  replace_by_key(combined.terrain.tiles, more.terrain.tiles,
                 [](const SrtmTile& t) { return t.name(); });
  // Duplicates within the new data itself are still errors: build the new data's keys alone too.
  auto built = World::build(combined);
  if (!built) return std::unexpected(built.error());

  auto fail_write = [&](std::string_view what) { return std::unexpected(db_error(db_, what)); };
  // Settings.
  {
    Stmt s(db_, "INSERT OR REPLACE INTO settings(key, value) VALUES (?, ?)");
    Stmt t(db_, "INSERT OR REPLACE INTO settings_text(key, value) VALUES (?, ?)");
    const WorldData& c = combined;
    if (!s.ok() || !t.ok()) return fail_write("settings");
    if (c.origin) {
      s.text(1, "origin_lat").real(2, c.origin->lat_deg).run();
      s.text(1, "origin_lon").real(2, c.origin->lon_deg).run();
    }
    s.text(1, "geoid_offset_m").real(2, c.datum.geoid_offset_m).run();
    if (c.datum.home_amsl_m) s.text(1, "home_amsl_m").real(2, *c.datum.home_amsl_m).run();
    s.text(1, "terrain_flat_amsl_m").real(2, c.terrain.flat_elevation_amsl_m).run();
    t.text(1, "name").text(2, c.name).run();
  }
  // Replace-by-key deletes (cascades delete plan waypoints and route points).
  auto erase = [&](const char* sql, const std::string& key) {
    Stmt d(db_, sql);
    return d.ok() && d.text(1, key).run();
  };
  for (const auto& w : more.waypoints) {
    if (!erase("DELETE FROM waypoints WHERE name = ?", w.name)) return fail_write("waypoints");
  }
  for (const auto& p : more.plans) {
    if (!erase("DELETE FROM plans WHERE name = ?", p.name)) return fail_write("plans");
  }
  for (const auto& x : more.sites) {
    if (!erase("DELETE FROM sites WHERE id = ?", x.id)) return fail_write("sites");
  }
  for (const auto& x : more.volumes) {
    if (!erase("DELETE FROM volumes WHERE id = ?", x.id)) return fail_write("volumes");
  }
  for (const auto& x : more.fences) {
    if (!erase("DELETE FROM fences WHERE id = ?", x.id)) return fail_write("fences");
  }
  for (const auto& x : more.obstacles) {
    if (!erase("DELETE FROM obstacles WHERE id = ?", x.id)) return fail_write("obstacles");
  }
  {
    Stmt s(db_, "INSERT INTO waypoints(name, lat, lon, alt_m, alt_ref) VALUES (?, ?, ?, ?, ?)");
    for (const auto& w : more.waypoints) {
      if (!s.text(1, w.name)
               .real(2, w.position.lat_deg)
               .real(3, w.position.lon_deg)
               .real(4, w.altitude.value_m)
               .text(5, ref_text(w.altitude.reference))
               .run())
        return fail_write("waypoints");
    }
  }
  {
    Stmt s(db_,
           "INSERT INTO plans(name, cruise_speed_mps, allow_shortcuts, survey_functions, "
           "home_lat, home_lon, home_amsl_m) VALUES (?, ?, ?, ?, ?, ?, ?)");
    Stmt w(db_,
           "INSERT INTO plan_waypoints(plan, seq, name, by_name, lat, lon, alt_m, alt_ref, "
           "speed_mps, tags, value, command, hold_s) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)");
    for (const auto& p : more.plans) {
      s.text(1, p.name)
          .real(2, p.cruise_speed_mps)
          .integer(3, p.allow_shortcuts ? 1 : 0)
          .text(4, join(p.survey_functions));
      s.opt(5, p.home ? std::optional(p.home->lat_deg) : std::nullopt)
          .opt(6, p.home ? std::optional(p.home->lon_deg) : std::nullopt)
          .opt(7, p.home_amsl_m);
      if (!s.run()) return fail_write("plans");
      long long seq = 0;
      for (const auto& x : p.waypoints) {
        w.text(1, p.name)
            .integer(2, seq++)
            .text(3, x.name)
            .integer(4, x.has_position ? 0 : 1)
            .real(5, x.position.lat_deg)
            .real(6, x.position.lon_deg)
            .real(7, x.altitude.value_m)
            .text(8, ref_text(x.altitude.reference))
            .real(9, x.speed_mps)
            .text(10, join(std::vector<std::string>(x.tags.begin(), x.tags.end())))
            .real(11, x.value)
            .integer(12, static_cast<int>(x.command))
            .real(13, x.hold_s);
        if (!w.run()) return fail_write("plan waypoints");
      }
    }
  }
  {
    Stmt s(db_,
           "INSERT INTO sites(id, name, kind, lat, lon, elevation_amsl_m, open) "
           "VALUES (?, ?, ?, ?, ?, ?, ?)");
    Stmt r(db_,
           "INSERT INTO sites_rtree(id, min_lat, max_lat, min_lon, max_lon) "
           "VALUES (last_insert_rowid(), ?, ?, ?, ?)");
    Stmt p(db_,
           "INSERT INTO site_route_points(site, route, route_name, seq, lat, lon, alt_m, "
           "alt_ref) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    for (const auto& x : more.sites) {
      if (!s.text(1, x.id)
               .text(2, x.name)
               .text(3, x.kind)
               .real(4, x.position.lat_deg)
               .real(5, x.position.lon_deg)
               .opt(6, x.elevation_amsl_m)
               .integer(7, x.open ? 1 : 0)
               .run())
        return fail_write("sites");
      if (!r.real(1, x.position.lat_deg)
               .real(2, x.position.lat_deg)
               .real(3, x.position.lon_deg)
               .real(4, x.position.lon_deg)
               .run())
        return fail_write("sites index");
      long long route = 0;
      for (const auto& rt : x.routes) {
        long long seq = 0;
        for (const auto& pt : rt.points) {
          if (!p.text(1, x.id)
                   .integer(2, route)
                   .text(3, rt.name)
                   .integer(4, seq++)
                   .real(5, pt.position.lat_deg)
                   .real(6, pt.position.lon_deg)
                   .real(7, pt.altitude.value_m)
                   .text(8, ref_text(pt.altitude.reference))
                   .run())
            return fail_write("route points");
        }
        ++route;
      }
    }
  }
  {
    Stmt s(db_,
           "INSERT INTO volumes(id, name, kind, owner, shape, ring, center_lat, center_lon, "
           "radius_m, lower_m, lower_ref, upper_m, upper_ref, t_start, t_end, min_lat, "
           "max_lat, min_lon, max_lon) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    Stmt r(db_,
           "INSERT INTO volumes_rtree(id, min_lat, max_lat, min_lon, max_lon) "
           "VALUES (last_insert_rowid(), ?, ?, ?, ?)");
    for (const auto& v : more.volumes) {
      const LatLonBox b = box_of(v.footprint);
      s.text(1, v.id).text(2, v.name).text(3, to_string(v.kind)).text(4, v.owner);
      bind_footprint(s, 5, v.footprint);
      s.real(10, v.band.lower.value_m)
          .text(11, ref_text(v.band.lower.reference))
          .real(12, v.band.upper.value_m)
          .text(13, ref_text(v.band.upper.reference))
          .real(14, v.window.start_s)
          .real(15, v.window.end_s);
      bind_box(s, 16, b);
      if (!s.run()) return fail_write("volumes");
      bind_box(r, 1, b);
      if (!r.run()) return fail_write("volumes index");
    }
  }
  {
    Stmt s(db_,
           "INSERT INTO fences(id, name, inclusion, requires_function, shape, ring, "
           "center_lat, center_lon, radius_m, lower_m, lower_ref, upper_m, upper_ref, "
           "min_lat, max_lat, min_lon, max_lon) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    Stmt r(db_,
           "INSERT INTO fences_rtree(id, min_lat, max_lat, min_lon, max_lon) "
           "VALUES (last_insert_rowid(), ?, ?, ?, ?)");
    for (const auto& f : more.fences) {
      const LatLonBox b = box_of(f.footprint);
      s.text(1, f.id).text(2, f.name).integer(3, f.inclusion ? 1 : 0).text(4, f.requires_function);
      bind_footprint(s, 5, f.footprint);
      s.real(10, f.band.lower.value_m)
          .text(11, ref_text(f.band.lower.reference))
          .real(12, f.band.upper.value_m)
          .text(13, ref_text(f.band.upper.reference));
      bind_box(s, 14, b);
      if (!s.run()) return fail_write("fences");
      bind_box(r, 1, b);
      if (!r.run()) return fail_write("fences index");
    }
  }
  {
    Stmt s(db_,
           "INSERT INTO obstacles(id, name, shape, ring, center_lat, center_lon, radius_m, "
           "top_m, top_ref, min_lat, max_lat, min_lon, max_lon) "
           "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)");
    Stmt r(db_,
           "INSERT INTO obstacles_rtree(id, min_lat, max_lat, min_lon, max_lon) "
           "VALUES (last_insert_rowid(), ?, ?, ?, ?)");
    for (const auto& o : more.obstacles) {
      const LatLonBox b = box_of(o.footprint);
      s.text(1, o.id).text(2, o.name);
      bind_footprint(s, 3, o.footprint);
      s.real(8, o.top.value_m).text(9, ref_text(o.top.reference));
      bind_box(s, 10, b);
      if (!s.run()) return fail_write("obstacles");
      bind_box(r, 1, b);
      if (!r.run()) return fail_write("obstacles index");
    }
  }
  {
    Stmt s(db_,
           "INSERT OR REPLACE INTO terrain_tiles(sw_lat, sw_lon, samples, heights) "
           "VALUES (?, ?, ?, ?)");
    for (const auto& t : more.terrain.tiles) {
      const auto bytes = encode_srtm_hgt(t);
      if (!s.integer(1, t.sw_lat_deg)
               .integer(2, t.sw_lon_deg)
               .integer(3, t.samples_per_side)
               .blob(4, bytes.data(), bytes.size())
               .run())
        return fail_write("terrain tiles");
    }
  }
  if (!tx.commit()) return fail_write("cannot commit the import");
  return {};
}

core::Result<WorldData> Database::read() const {
  WorldData d;
  auto broken = [&](std::string_view what) { return std::unexpected(db_error(db_, what)); };
  {
    Stmt s(db_, "SELECT key, value FROM settings");
    if (!s.ok()) return broken("settings");
    std::map<std::string, std::optional<double>> kv;
    while (s.row()) kv[s.col_text(0)] = s.col_opt(1);
    if (kv.count("origin_lat") && kv.count("origin_lon") && kv["origin_lat"] && kv["origin_lon"]) {
      d.origin = core::LatLon{*kv["origin_lat"], *kv["origin_lon"]};
    }
    if (kv.count("geoid_offset_m") && kv["geoid_offset_m"])
      d.datum.geoid_offset_m = *kv["geoid_offset_m"];
    if (kv.count("home_amsl_m")) d.datum.home_amsl_m = kv["home_amsl_m"];
    if (kv.count("terrain_flat_amsl_m") && kv["terrain_flat_amsl_m"]) {
      d.terrain.flat_elevation_amsl_m = *kv["terrain_flat_amsl_m"];
    }
    Stmt t(db_, "SELECT value FROM settings_text WHERE key = 'name'");
    if (t.ok() && t.row()) d.name = t.col_text(0);
  }
  {
    Stmt s(db_, "SELECT name, lat, lon, alt_m, alt_ref FROM waypoints ORDER BY rowid");
    if (!s.ok()) return broken("waypoints");
    while (s.row()) {
      NamedWaypoint w;
      w.name = s.col_text(0);
      w.position = {s.col_real(1), s.col_real(2)};
      w.altitude = {s.col_real(3), ref_of(s.col_text(4))};
      d.waypoints.push_back(std::move(w));
    }
  }
  {
    Stmt s(db_,
           "SELECT name, cruise_speed_mps, allow_shortcuts, survey_functions, home_lat, "
           "home_lon, home_amsl_m FROM plans ORDER BY rowid");
    Stmt w(db_,
           "SELECT name, by_name, lat, lon, alt_m, alt_ref, speed_mps, tags, value, command, "
           "hold_s FROM plan_waypoints WHERE plan = ? ORDER BY seq");
    if (!s.ok() || !w.ok()) return broken("plans");
    while (s.row()) {
      FlightPlan p;
      p.name = s.col_text(0);
      p.cruise_speed_mps = s.col_real(1);
      p.allow_shortcuts = s.col_int(2) != 0;
      p.survey_functions = split(s.col_text(3));
      if (!s.col_null(4) && !s.col_null(5)) p.home = core::LatLon{s.col_real(4), s.col_real(5)};
      p.home_amsl_m = s.col_opt(6);
      w.text(1, p.name);
      while (w.row()) {
        PlanWaypoint x;
        x.name = w.col_text(0);
        x.has_position = w.col_int(1) == 0;
        x.position = {w.col_real(2), w.col_real(3)};
        x.altitude = {w.col_real(4), ref_of(w.col_text(5))};
        x.speed_mps = w.col_real(6);
        for (auto& t : split(w.col_text(7))) x.tags.insert(std::move(t));
        x.value = w.col_real(8);
        x.command = static_cast<WaypointCommand>(w.col_int(9));
        x.hold_s = w.col_real(10);
        if (!x.has_position) x.position = {};
        p.waypoints.push_back(std::move(x));
      }
      w.run();  // reset for the next plan
      d.plans.push_back(std::move(p));
    }
  }
  {
    Stmt s(db_,
           "SELECT id, name, kind, lat, lon, elevation_amsl_m, open FROM sites ORDER BY rowid");
    Stmt r(db_,
           "SELECT route, route_name, lat, lon, alt_m, alt_ref FROM site_route_points "
           "WHERE site = ? ORDER BY route, seq");
    if (!s.ok() || !r.ok()) return broken("sites");
    while (s.row()) {
      LandingSite x;
      x.id = s.col_text(0);
      x.name = s.col_text(1);
      x.kind = s.col_text(2);
      x.position = {s.col_real(3), s.col_real(4)};
      x.elevation_amsl_m = s.col_opt(5);
      x.open = s.col_int(6) != 0;
      r.text(1, x.id);
      long long current = -1;
      while (r.row()) {
        if (r.col_int(0) != current) {
          current = r.col_int(0);
          x.routes.push_back({r.col_text(1), {}});
        }
        x.routes.back().points.push_back(
            {{r.col_real(2), r.col_real(3)}, {r.col_real(4), ref_of(r.col_text(5))}, {0, 0}, 0.0});
      }
      r.run();
      d.sites.push_back(std::move(x));
    }
  }
  {
    Stmt s(db_,
           "SELECT id, name, kind, owner, shape, ring, center_lat, center_lon, radius_m, "
           "lower_m, lower_ref, upper_m, upper_ref, t_start, t_end FROM volumes ORDER BY rowid");
    if (!s.ok()) return broken("volumes");
    while (s.row()) {
      AirspaceVolume v;
      v.id = s.col_text(0);
      v.name = s.col_text(1);
      v.kind = parse_volume_kind(s.col_text(2)).value_or(VolumeKind::reserved_other);
      v.owner = s.col_text(3);
      v.footprint = footprint_of(s, 4);
      v.band.lower = {s.col_real(9, -kInf), ref_of(s.col_text(10))};
      v.band.upper = {s.col_real(11, kInf), ref_of(s.col_text(12))};
      v.window = {s.col_real(13, -kInf), s.col_real(14, kInf)};
      d.volumes.push_back(std::move(v));
    }
  }
  {
    Stmt s(db_,
           "SELECT id, name, inclusion, requires_function, shape, ring, center_lat, "
           "center_lon, radius_m, lower_m, lower_ref, upper_m, upper_ref FROM fences "
           "ORDER BY rowid");
    if (!s.ok()) return broken("fences");
    while (s.row()) {
      Geofence f;
      f.id = s.col_text(0);
      f.name = s.col_text(1);
      f.inclusion = s.col_int(2) != 0;
      f.requires_function = s.col_text(3);
      f.footprint = footprint_of(s, 4);
      f.band.lower = {s.col_real(9, -kInf), ref_of(s.col_text(10))};
      f.band.upper = {s.col_real(11, kInf), ref_of(s.col_text(12))};
      d.fences.push_back(std::move(f));
    }
  }
  {
    Stmt s(db_,
           "SELECT id, name, shape, ring, center_lat, center_lon, radius_m, top_m, top_ref "
           "FROM obstacles ORDER BY rowid");
    if (!s.ok()) return broken("obstacles");
    while (s.row()) {
      Obstacle o;
      o.id = s.col_text(0);
      o.name = s.col_text(1);
      o.footprint = footprint_of(s, 2);
      o.top = {s.col_real(7), ref_of(s.col_text(8))};
      d.obstacles.push_back(std::move(o));
    }
  }
  {
    Stmt s(db_, "SELECT sw_lat, sw_lon, heights FROM terrain_tiles ORDER BY rowid");
    if (!s.ok()) return broken("terrain tiles");
    while (s.row()) {
      int n = 0;
      const void* p = s.col_blob(2, n);
      const std::string name =
          SrtmTile{static_cast<int>(s.col_int(0)), static_cast<int>(s.col_int(1)), 0, nullptr}
              .name();
      auto tile = parse_srtm_hgt(
          name + ".hgt", std::span(static_cast<const std::byte*>(p), static_cast<std::size_t>(n)));
      if (!tile) return std::unexpected(tile.error());
      d.terrain.tiles.push_back(std::move(*tile));
    }
  }
  return d;
}

core::Result<World> Database::load() const {
  auto d = read();
  if (!d) return std::unexpected(d.error());
  return World::build(std::move(*d));
}

core::Result<std::optional<NamedWaypoint>> Database::find_waypoint(std::string_view name) const {
  Stmt s(db_, "SELECT name, lat, lon, alt_m, alt_ref FROM waypoints WHERE name = ?");
  if (!s.ok()) return std::unexpected(db_error(db_, "waypoints"));
  s.text(1, name);
  if (!s.row()) return std::optional<NamedWaypoint>{};
  NamedWaypoint w;
  w.name = s.col_text(0);
  w.position = {s.col_real(1), s.col_real(2)};
  w.altitude = {s.col_real(3), ref_of(s.col_text(4))};
  return std::optional<NamedWaypoint>{std::move(w)};
}

core::Result<std::vector<std::string>> Database::volume_ids_in_box(core::LatLon sw,
                                                                   core::LatLon ne) const {
  Stmt s(db_,
         "SELECT v.id FROM volumes_rtree r JOIN volumes v ON v.rowid = r.id "
         "WHERE r.max_lat >= ? AND r.min_lat <= ? AND r.max_lon >= ? AND r.min_lon <= ? "
         "ORDER BY v.rowid");
  if (!s.ok()) return std::unexpected(db_error(db_, "volumes index"));
  s.real(1, sw.lat_deg).real(2, ne.lat_deg).real(3, sw.lon_deg).real(4, ne.lon_deg);
  std::vector<std::string> out;
  while (s.row()) out.push_back(s.col_text(0));
  return out;
}

}  // namespace haven::world
