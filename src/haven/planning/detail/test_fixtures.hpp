#pragma once
// Test-only fixtures shared by the planning and validation tests: an S1000-like compiled model
// built in code (so the tests do not depend on the FML loader) and a toy airspace of
// axis-aligned boxes over flat ground (so schema tests do not depend on the world's geometry).
// Header-only; not part of the library's API.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "haven/fml/compiled_model.hpp"
#include "haven/planning/environment.hpp"
#include "haven/planning/plan.hpp"

namespace haven::planning::testing {

struct Ids {
  static constexpr std::size_t lidar = 0, baro = 1, gps = 2, battery = 3;
};

// Modes ground/auto/manual/land; faults lidar/baro/gps/battery; functions precision_altitude,
// baro_altitude, gps_altitude, altitude (any), navigation, survey (all: precision_altitude,
// navigation), main_power, backup_power, propulsion (any). Impact: LIDAR lost → precision
// altitude lost, alt_agl_m ≥ 9.144. Refinement: {lidar, baro, gps} with altitude_check.
// Recovery backup_battery; `second_lidar` adds backup_lidar.
inline fml::CompiledModel s1000_model(bool second_lidar = false) {
  fml::CompiledModel m;
  m.system = "s1000";
  m.modes = {"ground", "auto", "manual", "land"};
  m.components = {{"autopilot", fml::kNone},   {"autopilot.lidar", 0}, {"autopilot.baro", 0},
                  {"autopilot.gps", 0},        {"power", fml::kNone},  {"power.main_battery", 4},
                  {"power.backup_battery", 4}, {"autopilot.lidar2", 0}};
  m.faults = {{"autopilot.lidar.stuck", 1, 0.01},
              {"autopilot.baro.drift", 2, 0.01},
              {"autopilot.gps.alt_error", 3, 0.01},
              {"power.main_battery.weak", 5, 0.01}};
  auto fn = [](std::string id, fml::Gate g, std::vector<std::size_t> ch,
               std::vector<std::size_t> impl) {
    fml::FunctionInfo f;
    f.id = std::move(id);
    f.gate = g;
    f.children = std::move(ch);
    f.implemented_by = std::move(impl);
    return f;
  };
  m.functions = {
      fn("precision_altitude", fml::Gate::all, {}, {1}),  // 0
      fn("baro_altitude", fml::Gate::all, {}, {2}),       // 1
      fn("gps_altitude", fml::Gate::all, {}, {3}),        // 2
      fn("altitude", fml::Gate::any, {0, 1, 2}, {}),      // 3
      fn("navigation", fml::Gate::all, {}, {3}),          // 4 (GPS position, not its altitude)
      fn("survey", fml::Gate::all, {0, 4}, {}),           // 5
      fn("main_power", fml::Gate::all, {}, {5}),          // 6
      fn("backup_power", fml::Gate::all, {}, {6}),        // 7
      fn("propulsion", fml::Gate::any, {6, 7}, {}),       // 8
  };
  // navigation is implemented by the GPS component; a GPS *altitude* error must not take it:
  // model it as implemented by the autopilot as a whole instead.
  m.functions[4].implemented_by = {};
  m.fault_functions = {{{0, 5}, {}}, {{1}, {}}, {{2}, {}}, {{6}, {}}};
  fml::Impact lidar;
  lidar.faults = {Ids::lidar};
  lidar.lost = {0};
  lidar.restrict["alt_agl_m"] = fml::Range{9.144, std::nullopt};
  fml::Impact battery;
  battery.faults = {Ids::battery};
  battery.restrict["climb_rate_mps"] = fml::Range{std::nullopt, 1.0};
  m.impacts = {lidar, battery};
  fml::Procedure check;
  check.id = "altitude_check";
  check.maneuver.climb_m = 4;
  check.maneuver.hold_s = 2;
  check.duration_s = 10;
  check.conditions.modes = {1};
  check.conditions.variables["alt_agl_m"] = fml::Range{2.0, std::nullopt};
  check.conditions.variables["ground_speed_mps"] = fml::Range{std::nullopt, 1.0};
  check.conditions.at_waypoint_tag = "ad_allowed";
  check.cost = 1;
  m.refinements = {{{Ids::lidar, Ids::baro, Ids::gps}, {check}}};
  fml::Recovery backup;
  backup.id = "backup_battery";
  backup.trigger = {Ids::battery};
  backup.conditions.modes = {1};
  backup.result_mode = 1;
  backup.restores = {6};
  backup.once = true;
  m.recoveries = {backup};
  if (second_lidar) {
    fml::Recovery l2;
    l2.id = "backup_lidar";
    l2.trigger = {Ids::lidar};
    l2.restores = {0, 5};
    l2.once = true;
    m.recoveries.push_back(l2);
  }
  return m;
}

// An axis-aligned box in space and time.
struct Box {
  std::string id;
  double x0, x1, y0, y1, z0, z1;
  double t0 = -INFINITY, t1 = INFINITY;
  std::string requires_function = {};  // fences
};

// Parametric clipping of a leg against a box: the entered fraction range, if any.
inline std::optional<std::pair<double, double>> clip(const Leg& leg, const Box& b) {
  double lo = 0, hi = 1;
  const double p0[3] = {leg.from.east_m, leg.from.north_m, leg.from.alt_amsl_m};
  const double p1[3] = {leg.to.east_m, leg.to.north_m, leg.to.alt_amsl_m};
  const double mn[3] = {b.x0, b.y0, b.z0}, mx[3] = {b.x1, b.y1, b.z1};
  for (int k = 0; k < 3; ++k) {
    const double d = p1[k] - p0[k];
    if (std::abs(d) < 1e-12) {
      if (p0[k] < mn[k] || p0[k] > mx[k]) return std::nullopt;
      continue;
    }
    double a = (mn[k] - p0[k]) / d, c = (mx[k] - p0[k]) / d;
    if (a > c) std::swap(a, c);
    lo = std::max(lo, a);
    hi = std::min(hi, c);
    if (lo > hi) return std::nullopt;
  }
  return std::pair{lo, hi};
}

inline Position at(const Leg& leg, double s) {
  return {leg.from.east_m + (leg.to.east_m - leg.from.east_m) * s,
          leg.from.north_m + (leg.to.north_m - leg.from.north_m) * s,
          leg.from.alt_amsl_m + (leg.to.alt_amsl_m - leg.from.alt_amsl_m) * s};
}

class ToyAirspace final : public Airspace {
 public:
  std::vector<Box> own, foreign, fences, obstacles;
  std::vector<LandingSiteInfo> sites;
  std::vector<std::pair<std::string, Route>> stored;  // site id → route

  double terrain_amsl_m(double, double) const override { return 0; }
  TerrainProfile terrain_along(const Leg& leg) const override {
    TerrainProfile p;
    const bool from_low = leg.from.alt_amsl_m <= leg.to.alt_amsl_m;
    p.min_agl_m = std::min(leg.from.alt_amsl_m, leg.to.alt_amsl_m);
    p.min_at = from_low ? leg.from : leg.to;
    p.max_agl_m = std::max(leg.from.alt_amsl_m, leg.to.alt_amsl_m);
    p.max_at = from_low ? leg.to : leg.from;
    return p;
  }
  std::optional<Hit> first_obstacle(const Leg& leg) const override {
    return first(leg, obstacles, {});
  }
  std::optional<Hit> first_foreign_volume(const Leg& leg,
                                          const std::vector<std::string>& exempt) const override {
    return first(leg, foreign, exempt);
  }
  std::optional<Hit> leaves_own_volume(const Leg& leg) const override {
    if (own.empty()) return std::nullopt;
    for (const auto& b : own) {
      auto c = clip(leg, b);
      if (c && c->first <= 1e-9 && c->second >= 1 - 1e-9) return std::nullopt;
    }
    return Hit{"own", leg.from, leg.t0_s};
  }
  std::vector<FenceCrossing> fence_crossings(const Leg& leg) const override {
    std::vector<FenceCrossing> out;
    for (const auto& b : fences) {
      auto c = clip(leg, b);
      if (!c || c->second - c->first < 1e-9) continue;
      out.push_back({b.id, b.requires_function.empty(), b.requires_function, at(leg, c->first),
                     leg.t0_s + (leg.t1_s - leg.t0_s) * c->first});
    }
    return out;
  }
  std::vector<std::string> foreign_volumes_at(const Position& p, double t) const override {
    std::vector<std::string> out;
    for (const auto& b : foreign)
      if (t >= b.t0 && t <= b.t1 && p.east_m >= b.x0 && p.east_m <= b.x1 && p.north_m >= b.y0 &&
          p.north_m <= b.y1 && p.alt_amsl_m >= b.z0 && p.alt_amsl_m <= b.z1)
        out.push_back(b.id);
    return out;
  }
  std::vector<LandingSiteInfo> landing_sites(const Position& from) const override {
    auto out = sites;
    for (auto& s : out)
      s.distance_m = std::hypot(s.position.east_m - from.east_m, s.position.north_m - from.north_m);
    std::stable_sort(out.begin(), out.end(),
                     [](const auto& a, const auto& b) { return a.distance_m < b.distance_m; });
    return out;
  }
  std::unique_ptr<RouteSource> routes(const LandingSiteInfo& site, const Position&, double,
                                      double cruise_agl_m) const override {
    std::vector<Route> out;
    for (const auto& [id, r] : stored)
      if (id == site.id) out.push_back(r);
    // A direct route always exists in the toy (the checks judge it).
    Route direct;
    direct.id = site.id + "/direct";
    direct.points.push_back({site.position.east_m, site.position.north_m, cruise_agl_m});
    out.push_back(direct);
    return std::make_unique<ListedRoutes>(std::move(out));
  }

 private:
  static std::optional<Hit> first(const Leg& leg, const std::vector<Box>& boxes,
                                  const std::vector<std::string>& exempt) {
    std::optional<Hit> best;
    double best_s = 2;
    for (const auto& b : boxes) {
      if (std::find(exempt.begin(), exempt.end(), b.id) != exempt.end()) continue;
      auto c = clip(leg, b);
      if (!c || c->second - c->first < 1e-9) continue;
      // Active during the part of the leg inside the box?
      const double ta = leg.t0_s + (leg.t1_s - leg.t0_s) * c->first;
      const double tb = leg.t0_s + (leg.t1_s - leg.t0_s) * c->second;
      if (tb < b.t0 || ta > b.t1) continue;
      if (c->first < best_s) {
        best_s = c->first;
        best = Hit{b.id, at(leg, c->first), ta};
      }
    }
    return best;
  }
};

// The same plan, step by step (what the searches that must agree compare).
inline bool same_plan(const Plan& a, const Plan& b) {
  if (a.terminal != b.terminal || a.severity != b.severity || a.goals_lost != b.goals_lost ||
      a.diagnoses != b.diagnoses || a.schemas != b.schemas || a.site != b.site ||
      a.route != b.route || a.energy_margin != b.energy_margin || a.duration_s != b.duration_s ||
      a.validated != b.validated || a.steps.size() != b.steps.size())
    return false;
  for (std::size_t i = 0; i < a.steps.size(); ++i)
    if (a.steps[i].label != b.steps[i].label || a.steps[i].position != b.steps[i].position ||
        a.steps[i].t_s != b.steps[i].t_s ||
        a.steps[i].soc_pessimistic != b.steps[i].soc_pessimistic)
      return false;
  return true;
}

}  // namespace haven::planning::testing
