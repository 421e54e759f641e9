#include "haven/planning/world_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "haven/routing/world_scene.hpp"

namespace haven::planning {

namespace {

world::FlightPoint fp(const Position& p, double t_s) {
  return world::FlightPoint{world::Point2{p.east_m, p.north_m}, p.alt_amsl_m, t_s};
}

Position at_fraction(const Leg& leg, double s) {
  return {leg.from.east_m + (leg.to.east_m - leg.from.east_m) * s,
          leg.from.north_m + (leg.to.north_m - leg.from.north_m) * s,
          leg.from.alt_amsl_m + (leg.to.alt_amsl_m - leg.from.alt_amsl_m) * s};
}

double t_at(const Leg& leg, double s) { return leg.t0_s + (leg.t1_s - leg.t0_s) * s; }

bool foreign(world::VolumeKind k) {
  return k == world::VolumeKind::reserved_other || k == world::VolumeKind::no_fly;
}

}  // namespace

WorldAirspace::WorldAirspace(const world::World& world, AirspaceOptions options)
    : world_(world), options_(options) {
  for (const auto& v : world_.volumes())
    if (v.kind == world::VolumeKind::own_operating) has_own_volume_ = true;
  // Fences that a function opens are left out, so a generated route may cross them and the
  // planner's fence check says which function the crossing needs (the paper's "flying over the
  // fence would require LIDAR precision navigation").
  for (const auto& f : world_.fences())
    if (!f.requires_function.empty())
      scene_options_.available_functions.insert(f.requires_function);
  scene_options_.inclusion = routing::InclusionSource::none;
}

WorldAirspace::~WorldAirspace() = default;

double WorldAirspace::terrain_amsl_m(double east_m, double north_m) const {
  return world_.terrain_amsl_m(world::Point2{east_m, north_m});
}

TerrainProfile WorldAirspace::terrain_along(const Leg& leg) const {
  TerrainProfile p;
  const auto c =
      world_.clearance(fp(leg.from, leg.t0_s), fp(leg.to, leg.t1_s), options_.terrain_step_m);
  p.min_agl_m = c.min_agl_m;
  p.min_at = at_fraction(leg, c.at_fraction);
  // The highest point above terrain: the ends, and samples between them (the world answers
  // the lowest; the ceiling is the planner's own concern).
  const double len = std::hypot(leg.to.east_m - leg.from.east_m, leg.to.north_m - leg.from.north_m);
  const int n = std::clamp(static_cast<int>(len / options_.terrain_step_m), 1, 1000);
  // Sample i of n and its height above the terrain.
  auto agl_at = [&](int i) {
    const Position q = at_fraction(leg, static_cast<double>(i) / n);
    return std::pair{q, q.alt_amsl_m - terrain_amsl_m(q.east_m, q.north_m)};
  };
  p.max_agl_m = -std::numeric_limits<double>::infinity();
  if (world_.terrain().flat() && finite(leg.from) && finite(leg.to)) {
    // Over flat terrain the samples' heights above it rise or fall monotonically along the leg
    // (a + (b - a) s is monotone in s in floating point too): the highest is the last sample
    // when the leg climbs, else the first — reported, as the scan below would, at the first
    // sample that reaches it (a climb's last samples may round to the same height).
    int top = 0;
    if (leg.to.alt_amsl_m - leg.from.alt_amsl_m > 0) {
      top = n;
      const double highest = agl_at(n).second;
      while (top > 0 && agl_at(top - 1).second == highest) --top;
    }
    std::tie(p.max_at, p.max_agl_m) = agl_at(top);
  } else {
    for (int i = 0; i <= n; ++i) {
      const auto [q, agl] = agl_at(i);
      if (agl > p.max_agl_m) {
        p.max_agl_m = agl;
        p.max_at = q;
      }
    }
  }
  if (!std::isfinite(p.min_agl_m)) {
    p.min_agl_m = std::min(leg.from.alt_amsl_m - terrain_amsl_m(leg.from.east_m, leg.from.north_m),
                           leg.to.alt_amsl_m - terrain_amsl_m(leg.to.east_m, leg.to.north_m));
    p.min_at = leg.from;
  }
  return p;
}

std::optional<Hit> WorldAirspace::first_obstacle(const Leg& leg) const {
  const auto hits = world_.obstacles_hit(fp(leg.from, leg.t0_s), fp(leg.to, leg.t1_s));
  const world::Crossing* first = nullptr;
  for (const auto& h : hits)
    if (!first || h.enter_fraction < first->enter_fraction) first = &h;
  if (!first) return std::nullopt;
  return Hit{world_.obstacles()[first->index].id, at_fraction(leg, first->enter_fraction),
             t_at(leg, first->enter_fraction)};
}

std::optional<Hit> WorldAirspace::first_foreign_volume(
    const Leg& leg, const std::vector<std::string>& exempt) const {
  const auto hits = world_.volumes_crossed(fp(leg.from, leg.t0_s), fp(leg.to, leg.t1_s));
  const world::Crossing* first = nullptr;
  for (const auto& h : hits) {
    const auto& v = world_.volumes()[h.index];
    if (!foreign(v.kind)) continue;
    if (std::find(exempt.begin(), exempt.end(), v.id) != exempt.end()) continue;
    if (!first || h.enter_fraction < first->enter_fraction) first = &h;
  }
  if (!first) return std::nullopt;
  return Hit{world_.volumes()[first->index].id, at_fraction(leg, first->enter_fraction),
             t_at(leg, first->enter_fraction)};
}

std::optional<Hit> WorldAirspace::leaves_own_volume(const Leg& leg) const {
  if (!has_own_volume_) return std::nullopt;
  std::vector<std::pair<double, double>> pieces;
  for (const auto& h : world_.volumes_crossed(fp(leg.from, leg.t0_s), fp(leg.to, leg.t1_s)))
    if (world_.volumes()[h.index].kind == world::VolumeKind::own_operating)
      pieces.emplace_back(h.enter_fraction, h.exit_fraction);
  // A leg of zero length (a hover) is one point: inside if some own volume contains it.
  const double len =
      std::hypot(leg.to.east_m - leg.from.east_m, leg.to.north_m - leg.from.north_m) +
      std::abs(leg.to.alt_amsl_m - leg.from.alt_amsl_m);
  if (len < 1e-9) {
    for (std::size_t i : world_.volumes_at(fp(leg.from, leg.t0_s)))
      if (world_.volumes()[i].kind == world::VolumeKind::own_operating) return std::nullopt;
    return Hit{"own", leg.from, leg.t0_s};
  }
  std::sort(pieces.begin(), pieces.end());
  double covered = 0;
  constexpr double kEps = 1e-9;
  for (const auto& [a, b] : pieces) {
    if (a > covered + kEps) break;
    covered = std::max(covered, b);
  }
  if (covered >= 1 - kEps) return std::nullopt;
  return Hit{"own", at_fraction(leg, covered), t_at(leg, covered)};
}

std::vector<FenceCrossing> WorldAirspace::fence_crossings(const Leg& leg) const {
  std::vector<FenceCrossing> out;
  for (const auto& h : world_.fences_crossed(fp(leg.from, leg.t0_s), fp(leg.to, leg.t1_s))) {
    const auto& f = world_.fences()[h.index];
    FenceCrossing c;
    c.id = f.id;
    c.requires_function = f.requires_function;
    c.exclusion = f.requires_function.empty();
    c.where = at_fraction(leg, h.enter_fraction);
    c.t_s = t_at(leg, h.enter_fraction);
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(),
            [](const FenceCrossing& a, const FenceCrossing& b) { return a.t_s < b.t_s; });
  return out;
}

std::vector<std::string> WorldAirspace::foreign_volumes_at(const Position& p, double t_s) const {
  std::vector<std::string> out;
  for (std::size_t i : world_.volumes_at(fp(p, t_s)))
    if (foreign(world_.volumes()[i].kind)) out.push_back(world_.volumes()[i].id);
  return out;
}

std::vector<LandingSiteInfo> WorldAirspace::landing_sites(const Position& from) const {
  std::vector<LandingSiteInfo> out;
  for (const auto& sd : world_.sites_near(world::Point2{from.east_m, from.north_m},
                                          std::numeric_limits<double>::infinity(), false)) {
    const auto& s = world_.sites()[sd.index];
    LandingSiteInfo info;
    info.id = s.id;
    info.position = {s.enu.x(), s.enu.y(), s.ground_amsl_m};
    info.distance_m = sd.distance_m;
    if (!s.open) {
      info.usable = false;
      info.unusable_reason = fmt::format("site {} is closed", s.id);
    }
    // A site inside a no-fly zone is never chosen, whatever the zone's time window.
    for (const auto& v : world_.volumes()) {
      if (v.kind != world::VolumeKind::no_fly || !info.usable) continue;
      if (boost::geometry::covered_by(s.enu, v.footprint.enu_polygon)) {
        info.usable = false;
        info.unusable_reason = fmt::format("site {} lies inside no-fly zone {}", s.id, v.id);
      }
    }
    out.push_back(std::move(info));
  }
  return out;
}

std::shared_ptr<const routing::Router> WorldAirspace::router_for(double cruise_amsl_m,
                                                                 double t_s) const {
  routing::WorldSceneOptions scene_options = scene_options_;
  scene_options.until_s = t_s + options_.horizon_s;
  // The cache is asked every query: its key names the keep-outs without copying one; the scene
  // (their outlines) is built only for a router not built before.
  auto key = routing::keep_out_refs(world_, cruise_amsl_m, t_s, scene_options);
  auto it = routers_.find(key);
  if (it == routers_.end()) {
    if (routers_.size() >= std::max<std::size_t>(options_.max_cached_routers, 1)) routers_.clear();
    const routing::Scene scene =
        routing::keep_outs_from_world(world_, cruise_amsl_m, t_s, scene_options);
    auto built = routing::Router::build(scene, {options_.route_margin_m});
    std::shared_ptr<const routing::Router> router;
    if (built) router = std::make_shared<const routing::Router>(std::move(*built));
    it = routers_.emplace(std::move(key), std::move(router)).first;
  }
  return it->second;
}

// A site's stored routes, then the generated ones (routing's world adapter: around the keep-outs
// that matter at this time and height), the router asked only when the stored ones are used up
// and for an alternative only when one is pulled.
class WorldAirspace::SiteRoutes final : public RouteSource {
 public:
  SiteRoutes(const WorldAirspace& airspace, const world::LandingSite& site,
             const LandingSiteInfo& info, const Position& from, double t_s, double cruise_agl_m)
      : airspace_(airspace),
        site_(site),
        info_(info),
        from_(from),
        t_s_(t_s),
        cruise_agl_m_(cruise_agl_m) {}

  std::optional<Route> next() override {
    if (next_stored_ < site_.routes.size()) return stored(site_.routes[next_stored_++]);
    if (!query_) {
      const double cruise_amsl =
          airspace_.terrain_amsl_m(from_.east_m, from_.north_m) + cruise_agl_m_;
      router_ = airspace_.router_for(cruise_amsl, t_s_);
      if (!router_) return std::nullopt;
      query_.emplace(router_->query(routing::Point{from_.east_m, from_.north_m},
                                    routing::Point{info_.position.east_m, info_.position.north_m},
                                    airspace_.options_.route_alternatives));
    }
    auto generated = query_->next();
    if (!generated) return std::nullopt;
    Route route;
    route.id = info_.id + "/generated:" + std::to_string(next_generated_++);
    const auto& pts = generated->points;
    route.points.reserve(std::max<std::size_t>(pts.size(), 2) - 1);
    for (std::size_t i = 1; i < pts.size(); ++i)
      route.points.push_back(above(pts[i].x(), pts[i].y(), 0));
    if (route.points.empty())
      route.points.push_back(above(info_.position.east_m, info_.position.north_m, 0));
    return route;
  }

 private:
  Position above(double e, double n, double alt_floor) const {
    return Position{e, n, std::max(alt_floor, airspace_.terrain_amsl_m(e, n) + cruise_agl_m_)};
  }

  Route stored(const world::EmergencyRoute& r) const {
    Route route;
    route.id = info_.id + "/stored:" + r.name;
    route.stored = true;
    route.points.reserve(r.points.size() + 1);
    for (const auto& p : r.points)
      route.points.push_back(above(p.enu.x(), p.enu.y(), p.alt_amsl_m));
    if (route.points.empty() ||
        std::hypot(route.points.back().east_m - info_.position.east_m,
                   route.points.back().north_m - info_.position.north_m) > 1.0)
      route.points.push_back(above(info_.position.east_m, info_.position.north_m, 0));
    return route;
  }

  const WorldAirspace& airspace_;
  const world::LandingSite& site_;
  LandingSiteInfo info_;
  Position from_;
  double t_s_;
  double cruise_agl_m_;
  std::size_t next_stored_ = 0;
  std::size_t next_generated_ = 0;
  std::shared_ptr<const routing::Router> router_;  // keeps the query's router alive
  std::optional<routing::RouteQuery> query_;
};

std::unique_ptr<RouteSource> WorldAirspace::routes(const LandingSiteInfo& site,
                                                   const Position& from, double t_s,
                                                   double cruise_agl_m) const {
  const world::LandingSite* s = world_.find_site(site.id);
  if (!s) return std::make_unique<ListedRoutes>(std::vector<Route>{});
  return std::make_unique<SiteRoutes>(*this, *s, site, from, t_s, cruise_agl_m);
}

PrognosticsEnergy::PrognosticsEnergy(const prognostics::Aircraft& aircraft)
    : predictor_(aircraft.predictor()),
      nominal_(aircraft.nominal_limits()),
      pessimistic_(aircraft.pessimistic_limits()),
      corner_(aircraft.uncertainty.corner()) {
  // The planner checks the reserves itself (with place and time); only the pack's own limits
  // (voltage, current, no solution) come from the prediction as events.
  for (auto* l : {&nominal_, &pessimistic_}) {
    l->reserve_soc_fraction = 0;
    l->touchdown_reserve_soc_fraction = 0;
    l->hover_allowance_s = 0;
  }
  corner_.start_soc_offset = 0;  // applied once, to the root's pessimistic charge
}

PrognosticsEnergy::Segments PrognosticsEnergy::segments_of(double horizontal_m, double speed_mps,
                                                           double climb_m, double vertical_rate_mps,
                                                           double hover_s) {
  Segments s;
  const double t_h = speed_mps > 0 ? horizontal_m / speed_mps : 0;
  const double t_v = vertical_rate_mps > 0 ? std::abs(climb_m) / vertical_rate_mps : 0;
  const double t_move = std::max(t_h, t_v);
  if (t_move > 0) {
    s.segments[s.count].duration_s = t_move;
    s.segments[s.count].ground_speed_mps = horizontal_m / t_move;
    s.segments[s.count].climb_mps = climb_m / t_move;
    ++s.count;
  }
  if (hover_s > 0) {
    s.segments[s.count].duration_s = hover_s;
    ++s.count;
  }
  s.duration_s = t_move + hover_s;
  return s;
}

namespace {

std::string event_text(const prognostics::Event& e, std::string_view run) {
  return fmt::format("{} ({} run, {:.2f} V, {:.1f} A)", prognostics::to_string(e.kind), run,
                     e.voltage_v, e.current_a);
}

}  // namespace

// fly is its two halves: the pessimistic run (fly_pessimistic), then the nominal one (fly_with).
SegmentEnergy PrognosticsEnergy::fly(const Battery& start, double horizontal_m, double speed_mps,
                                     double climb_m, double vertical_rate_mps,
                                     double hover_s) const {
  const Segments segs = segments_of(horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
  return nominal_half(segs, start, pessimistic_half(segs, start));
}

PessimisticSegment PrognosticsEnergy::fly_pessimistic(const Battery& start, double horizontal_m,
                                                      double speed_mps, double climb_m,
                                                      double vertical_rate_mps,
                                                      double hover_s) const {
  return pessimistic_half(segments_of(horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s),
                          start);
}

SegmentEnergy PrognosticsEnergy::fly_with(const Battery& start, double horizontal_m,
                                          double speed_mps, double climb_m,
                                          double vertical_rate_mps, double hover_s,
                                          const PessimisticSegment& pessimistic) const {
  return nominal_half(segments_of(horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s),
                      start, pessimistic);
}

PessimisticSegment PrognosticsEnergy::pessimistic_half(const Segments& segs,
                                                       const Battery& start) const {
  PessimisticSegment p;
  p.duration_s = segs.duration_s;
  p.soc_pessimistic = start.soc_pessimistic;
  if (segs.count == 0) return p;  // nothing flown: the start
  const auto pes = pessimistic_run(segs.span(), start);
  p.soc_pessimistic = pes.end_soc_fraction;
  p.completed = pes.completed;
  if (pes.first_event) {
    p.event = event_text(*pes.first_event, "pessimistic");
    p.event_t_s = pes.first_event->t_s;
  }
  return p;
}

SegmentEnergy PrognosticsEnergy::nominal_half(const Segments& segs, const Battery& start,
                                              const PessimisticSegment& pessimistic) const {
  SegmentEnergy e;
  e.duration_s = segs.duration_s;
  if (segs.count == 0) {
    e.end = start;
    e.min_soc_pessimistic = start.soc_pessimistic;
    return e;
  }
  const auto nom =
      predictor_.predict(segs.span(), std::clamp(start.soc_nominal, 0.0, 1.0), nominal_);
  e.end.soc_nominal = nom.end_soc_fraction;
  e.end.soc_pessimistic = pessimistic.soc_pessimistic;
  e.min_soc_pessimistic = std::min(start.soc_pessimistic, pessimistic.soc_pessimistic);
  // The pessimistic run's event first, then the nominal run's.
  if (pessimistic.event) {
    e.event = pessimistic.event;
    e.event_t_s = pessimistic.event_t_s;
  } else if (nom.first_event) {
    e.event = event_text(*nom.first_event, "nominal");
    e.event_t_s = nom.first_event->t_s;
  }
  if (!pessimistic.completed && !e.event) e.event = "the pack cannot deliver the power";
  return e;
}

prognostics::Prediction PrognosticsEnergy::pessimistic_run(
    std::span<const prognostics::Segment> segments, const Battery& start) const {
  return predictor_.predict(segments, std::clamp(start.soc_pessimistic, 0.0, 1.0), pessimistic_,
                            corner_);
}

double PrognosticsEnergy::min_soc_for_distance(double distance_m, double max_speed_mps) const {
  if (!(max_speed_mps > 0) || !std::isfinite(distance_m) || distance_m <= 0) return 0;
  // The corner never flies on less than its hover power (forward factor 1, no benefit), and
  // its charge is at most energy / (charge × full voltage) per joule for either battery form.
  const auto& bat = predictor_.battery();
  const prognostics::BatteryFactors f{corner_.battery.capacity_factor, 1.0};
  const double denom = std::max(bat.energy_j(f), bat.charge_c(f) * bat.ocv_v(1.0));
  if (!(denom > 0)) return 0;
  const double p = predictor_.power_model().hover_power_w() * corner_.power.hover_factor;
  return p * (distance_m / max_speed_mps) / denom;
}

Mission mission_from_plan(const world::FlightPlan& plan, std::size_t first) {
  Mission m;
  m.id = plan.name;
  m.allow_shortcuts = plan.allow_shortcuts;
  m.survey_functions = plan.survey_functions;
  for (std::size_t i = first; i < plan.waypoints.size(); ++i) {
    const auto& w = plan.waypoints[i];
    Waypoint out;
    out.id = w.name.empty() ? fmt::format("wp{}", i) : w.name;
    out.position = {w.enu.x(), w.enu.y(), w.alt_amsl_m};
    out.speed_mps = w.speed_mps > 0 ? w.speed_mps : plan.cruise_speed_mps;
    out.survey = w.has(world::tags::kSurvey);
    out.no_skip = w.has(world::tags::kNoSkip);
    out.ad_allowed = w.has(world::tags::kAdAllowed);
    out.tags.assign(w.tags.begin(), w.tags.end());
    out.value = w.value;
    m.waypoints.push_back(std::move(out));
  }
  return m;
}

AircraftLimits limits_from_aircraft(const prognostics::Aircraft& a) {
  AircraftLimits l;
  if (a.speeds.cruise_speed_mps > 0) l.cruise_speed_mps = a.speeds.cruise_speed_mps;
  if (a.speeds.max_speed_mps > 0) l.max_speed_mps = a.speeds.max_speed_mps;
  if (a.speeds.max_climb_mps > 0) l.max_climb_mps = a.speeds.max_climb_mps;
  if (a.speeds.max_descent_mps > 0) l.max_descent_mps = a.speeds.max_descent_mps;
  l.soc_reserve = a.reserves.pessimistic_reserve_soc;
  l.soc_landing_reserve = a.reserves.pessimistic_touchdown_soc;
  l.landing_hover_s = a.reserves.hover_allowance_s;
  return l;
}

Health health_from_diagnosis(const diagnosis::Diagnosis& d, const fml::CompiledModel& model) {
  Health h;
  h.labels.resize(model.faults.size(), FaultLabel::unknown);
  for (std::size_t f = 0; f < d.faults.size() && f < h.labels.size(); ++f) {
    switch (d.faults[f].label) {
      case diagnosis::Label::good: h.labels[f] = FaultLabel::good; break;
      case diagnosis::Label::bad: h.labels[f] = FaultLabel::bad; break;
      case diagnosis::Label::suspect: h.labels[f] = FaultLabel::suspect; break;
      case diagnosis::Label::unknown: h.labels[f] = FaultLabel::unknown; break;
    }
  }
  for (const auto& g : d.groups) {
    AmbiguityGroup out;
    out.faults = g.faults;
    for (const auto& rp : g.procedures) {
      const auto& ref = rp.procedure;
      if (ref.refinement < model.refinements.size() &&
          ref.procedure < model.refinements[ref.refinement].procedures.size())
        out.ranked_procedures.push_back(
            model.refinements[ref.refinement].procedures[ref.procedure].id);
    }
    h.groups.push_back(std::move(out));
  }
  return h;
}

}  // namespace haven::planning
