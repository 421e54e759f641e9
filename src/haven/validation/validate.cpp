#include "haven/validation/validate.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <set>

#include <boost/geometry/algorithms/covered_by.hpp>
#include <boost/geometry/algorithms/expand.hpp>
#include <boost/geometry/algorithms/within.hpp>
#include <boost/geometry/geometries/linestring.hpp>
#include <fmt/format.h>

namespace haven::validation {

namespace {

namespace bg = boost::geometry;
using planning::Position;
using planning::Step;
using planning::StepKind;

constexpr double kInf = std::numeric_limits<double>::infinity();

// What the validator believes the aircraft can do: its own reading of the model (not the
// planner's capabilities code). Faults assumed present: BAD, SUSPECT, and every group member.
struct Belief {
  double floor_agl_m = -kInf;
  double ceiling_agl_m = kInf;
  double max_speed_mps = kInf;
  double max_climb_mps = kInf;
  double max_descent_mps = kInf;
  // Available functions by model index (a set of their ids cost an allocation per function on
  // every plan checked).
  const fml::CompiledModel* model = nullptr;
  std::vector<char> up;
  bool available(const std::string& function) const {
    if (!model) return false;
    const std::size_t i = model->function_index(function);
    return i != fml::kNone && i < up.size() && up[i];
  }
};

Belief believe(const fml::CompiledModel* model, const planning::Health* health,
               const std::set<std::string>& recoveries) {
  Belief b;
  if (!model) return b;
  const std::size_t nf = model->faults.size();
  std::vector<bool> present(nf, false);
  if (health) {
    for (std::size_t f = 0; f < health->labels.size() && f < nf; ++f)
      present[f] = health->labels[f] == planning::FaultLabel::bad ||
                   health->labels[f] == planning::FaultLabel::suspect;
    for (const auto& g : health->groups)
      for (std::size_t f : g.faults)
        if (f < nf) present[f] = true;
  }
  std::vector<bool> handled(nf, false);
  std::set<std::size_t> restored;
  for (const auto& r : model->recoveries) {
    if (!recoveries.count(r.id)) continue;
    for (std::size_t f : r.trigger)
      if (f < nf) handled[f] = true;
    restored.insert(r.restores.begin(), r.restores.end());
  }
  const std::size_t nfn = model->functions.size();
  std::vector<bool> lost(nfn, false);
  auto restrict_with = [&](const std::map<std::string, fml::Range>& ranges) {
    for (const auto& [var, r] : ranges) {
      if (var == "alt_agl_m") {
        if (r.min) b.floor_agl_m = std::max(b.floor_agl_m, *r.min);
        if (r.max) b.ceiling_agl_m = std::min(b.ceiling_agl_m, *r.max);
      } else if (var == "ground_speed_mps" || var == "speed_mps" || var == "airspeed_mps") {
        if (r.max) b.max_speed_mps = std::min(b.max_speed_mps, *r.max);
      } else if (var == "climb_rate_mps") {
        if (r.max) b.max_climb_mps = std::min(b.max_climb_mps, *r.max);
      } else if (var == "descent_rate_mps") {
        if (r.max) b.max_descent_mps = std::min(b.max_descent_mps, *r.max);
      }
    }
  };
  for (std::size_t f = 0; f < nf; ++f) {
    if (!present[f]) continue;
    if (f < model->fault_functions.size())
      for (std::size_t fn : model->fault_functions[f].lost)
        if (fn < nfn) lost[fn] = true;
  }
  for (const auto& imp : model->impacts) {
    bool any = false, all_handled = !imp.faults.empty();
    for (std::size_t f : imp.faults)
      if (f >= nf || !handled[f]) all_handled = false;
    if (imp.faults.size() == 1) {
      any = imp.faults[0] < nf && present[imp.faults[0]];
    } else if (health) {
      // A group's impact holds while a group of two or more of its faults is ambiguous.
      for (const auto& g : health->groups) {
        if (g.faults.size() < 2) continue;
        bool sub = true;
        for (std::size_t f : g.faults)
          sub = sub && std::find(imp.faults.begin(), imp.faults.end(), f) != imp.faults.end();
        any = any || sub;
      }
    }
    if (!any || all_handled) continue;
    for (std::size_t fn : imp.lost)
      if (fn < nfn) lost[fn] = true;
    restrict_with(imp.restrict);
  }
  for (const auto& r : model->recoveries)
    if (recoveries.count(r.id)) restrict_with(r.restrict);
  // Fixed point over the AND/OR tree: start with everything available, remove until stable.
  std::vector<bool> up(nfn, true);
  for (std::size_t i = 0; i < nfn; ++i)
    if (lost[i]) up[i] = false;
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < nfn; ++i) {
      const auto& fn = model->functions[i];
      if (!up[i] || fn.children.empty()) continue;
      std::size_t ok = 0, total = 0;
      for (std::size_t ch : fn.children)
        if (ch < nfn) {
          ++total;
          ok += up[ch] ? 1 : 0;
        }
      const bool holds = fn.gate == fml::Gate::all ? ok == total : ok > 0;
      if (!holds) {
        up[i] = false;
        changed = true;
      }
    }
  }
  for (std::size_t i : restored)
    if (i < nfn) up[i] = true;
  b.model = model;
  b.up.assign(up.begin(), up.end());
  return b;
}

bool emergency_schema(const std::string& s) { return s == "DA" || s == "LI" || s == "P"; }

struct Sample {
  Position p;
  double t_s;
};

// The samples of one leg, made one at a time as they are checked rather than stored: `count`
// of them; a maneuver's go up from its spot to `top_amsl_m` in the first half of its time.
struct LegSamples {
  std::size_t count = 0;
  bool maneuver = false;
  Position from, to;
  double t0_s = 0, dt_s = 0, top_amsl_m = 0;
  int n = 1;
  Sample at(std::size_t i) const {
    const int k = static_cast<int>(i);
    if (maneuver)
      return {{to.east_m, to.north_m, to.alt_amsl_m + (top_amsl_m - to.alt_amsl_m) * k / n},
              t0_s + dt_s * 0.5 * k / n};
    const double s = static_cast<double>(k) / n;
    return {{from.east_m + (to.east_m - from.east_m) * s,
             from.north_m + (to.north_m - from.north_m) * s,
             from.alt_amsl_m + (to.alt_amsl_m - from.alt_amsl_m) * s},
            t0_s + dt_s * s};
  }
};

}  // namespace

ValidateOptions options_for(const prognostics::Aircraft& a) {
  ValidateOptions o;
  if (a.speeds.max_speed_mps > 0) o.max_speed_mps = a.speeds.max_speed_mps;
  if (a.speeds.max_climb_mps > 0) o.max_climb_mps = a.speeds.max_climb_mps;
  if (a.speeds.max_descent_mps > 0) o.max_descent_mps = a.speeds.max_descent_mps;
  o.soc_reserve = a.reserves.pessimistic_reserve_soc;
  o.soc_landing_reserve = a.reserves.pessimistic_touchdown_soc;
  return o;
}

namespace {

// validate, with the aircraft's battery model built already (`battery`: aircraft->predictor(),
// given whenever `aircraft` is).
Report check_plan(const planning::Plan& plan, const world::World& world,
                  const prognostics::Aircraft* aircraft, const prognostics::Predictor* battery,
                  const fml::CompiledModel* model, const planning::Health* health,
                  const planning::State* start, const ValidateOptions& opt) {
  Report rep;
  auto violate = [&](std::string rule, std::string detail, const Position& where, double t,
                     std::size_t step) {
    // One violation per rule and step is enough to explain the plan's failure.
    for (const auto& v : rep.violations)
      if (v.rule == rule && v.step == step) return;
    rep.violations.push_back({std::move(rule), std::move(detail), where, t, step});
  };
  if (plan.terminal == planning::Terminal::parachute) return rep;

  std::set<std::string> recoveries;
  if (start) recoveries.insert(start->recoveries_used.begin(), start->recoveries_used.end());

  // The volumes the plan starts inside may be left on the first moving leg.
  const world::FlightPoint start_fp{world::Point2{plan.start.east_m, plan.start.north_m},
                                    plan.start.alt_amsl_m, plan.start_t_s};
  std::vector<std::size_t> start_inside;  // sorted (volumes_at sorts)
  if (finite(plan.start)) start_inside = world.volumes_at(start_fp);
  bool has_own = false;
  for (const auto& v : world.volumes())
    if (v.kind == world::VolumeKind::own_operating) has_own = true;

  Position prev = plan.start;
  double prev_t = plan.start_t_s;
  if (!finite(prev) || !std::isfinite(prev_t)) {
    violate("timeline", "the plan's start is not finite", prev, prev_t, 0);
    return rep;
  }
  bool moved_horizontally = false;
  bool left_start_volumes = start_inside.empty();
  std::vector<prognostics::Segment> segments;
  double hover_after_s = 0;
  std::vector<char> fence_matters;
  std::vector<std::size_t> near_volumes;  // whose boxes the leg's samples meet
  std::vector<std::size_t> in_now;        // sorted

  // What the aircraft can do changes only when a reconfiguration adds a recovery.
  Belief belief = believe(model, health, recoveries);
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const Step& st = plan.steps[i];
    if (st.kind == StepKind::reconfigure && recoveries.insert(st.label).second)
      belief = believe(model, health, recoveries);
    const double floor = std::max(opt.min_agl_m, belief.floor_agl_m);
    const double ceiling = std::min(opt.max_agl_m, belief.ceiling_agl_m);
    if (!finite(st.position) || !std::isfinite(st.t_s)) {
      violate("timeline", "non-finite step", prev, prev_t, i);
      return rep;
    }
    const double dt = st.t_s - prev_t;
    if (dt < -1e-9) violate("timeline", "time runs backwards", st.position, st.t_s, i);
    const double dh =
        std::hypot(st.position.east_m - prev.east_m, st.position.north_m - prev.north_m);
    const double dz = st.position.alt_amsl_m - prev.alt_amsl_m;
    const bool emergency = emergency_schema(st.schema) || st.emergency;
    const bool landing = st.kind == StepKind::land;

    // Speeds rebuilt from the timeline.
    const double vmax = std::min(opt.max_speed_mps, belief.max_speed_mps);
    const double cmax = std::min(opt.max_climb_mps, belief.max_climb_mps);
    const double dmax = std::min(opt.max_descent_mps, belief.max_descent_mps);
    if (st.kind == StepKind::go_to || st.kind == StepKind::land) {
      if (dh > 1e-6 && (dt <= 0 || dh / dt > vmax * 1.001))
        violate("speed",
                fmt::format("{:.2f} m/s over the ground, the limit is {:.2f}",
                            dt > 0 ? dh / dt : kInf, vmax),
                st.position, st.t_s, i);
      if (dz > 1e-6 && (dt <= 0 || dz / dt > cmax * 1.001))
        violate("climb",
                fmt::format("{:.2f} m/s up, the limit is {:.2f}", dt > 0 ? dz / dt : kInf, cmax),
                st.position, st.t_s, i);
      if (dz < -1e-6 && (dt <= 0 || -dz / dt > dmax * 1.001))
        violate("climb",
                fmt::format("{:.2f} m/s down, the limit is {:.2f}", dt > 0 ? -dz / dt : kInf, dmax),
                st.position, st.t_s, i);
    }

    // Samples along the leg (a maneuver: up and down over its spot).
    LegSamples samples{.from = prev, .to = st.position, .t0_s = prev_t, .dt_s = dt};
    if (st.kind == StepKind::maneuver) {
      samples.maneuver = true;
      samples.top_amsl_m = st.position.alt_amsl_m + std::max(0.0, st.maneuver_climb_m);
      samples.n =
          std::max(2, static_cast<int>(std::ceil(std::max(0.0, st.maneuver_climb_m) / opt.step_m)));
      samples.count = static_cast<std::size_t>(samples.n) + 1;
      if (st.maneuver_climb_m > 0 && cmax > 0 && dmax > 0) {
        const double t_up = st.maneuver_climb_m / cmax, t_down = st.maneuver_climb_m / dmax;
        if (dt + 1e-6 < t_up + t_down)
          violate("climb", "the maneuver is faster than the climb and descent limits allow",
                  st.position, st.t_s, i);
        const double hold = std::max(0.0, dt - t_up - t_down);
        segments.push_back({t_up, 0, st.maneuver_climb_m / t_up});
        if (hold > 0) segments.push_back({hold, 0, 0});
        segments.push_back({t_down, 0, -st.maneuver_climb_m / t_down});
      } else if (dt > 0) {
        segments.push_back({dt, 0, 0});
      }
    } else if (st.kind == StepKind::go_to || st.kind == StepKind::land) {
      const double len = std::hypot(dh, dz);
      int n = static_cast<int>(std::ceil(std::max(len / opt.step_m, dt / opt.step_s)));
      n = std::clamp(n, 1, static_cast<int>(std::min<std::size_t>(opt.max_samples, 1u << 20)));
      samples.n = n;
      samples.count = static_cast<std::size_t>(n) + 1;
      if (dt > 0) segments.push_back({dt, dh / dt, dz / dt});
    } else if (dt > 0) {
      segments.push_back({dt, 0, 0});
    }

    // Fences this leg cannot violate, decided once for the whole leg by Boost.Geometry: an
    // exclusion whose box the leg's box misses, an inclusion that covers the whole leg. The
    // samples test only the others.
    fence_matters.assign(world.fences().size(), 1);
    // The first and the last sample bound every other one in each coordinate (a + (b - a) s
    // is monotone in s in floating point too), so their box is the box of all the samples.
    const Sample first = samples.count ? samples.at(0) : Sample{};
    const Sample last = samples.count ? samples.at(samples.count - 1) : Sample{};
    if (samples.count) {
      const world::Point2 from_xy{first.p.east_m, first.p.north_m};
      const world::Point2 to_xy{last.p.east_m, last.p.north_m};
      const bg::model::linestring<world::Point2> leg{from_xy, to_xy};
      const auto leg_box = bg::return_envelope<world::Box2>(leg);
      for (std::size_t k = 0; k < world.fences().size(); ++k) {
        const auto& fp = world.fences()[k].footprint;
        if (fp.shape != world::Shape::polygon) continue;
        if (world.fences()[k].inclusion)
          fence_matters[k] =
              !(bg::covered_by(from_xy, fp.enu_polygon) && bg::covered_by(to_xy, fp.enu_polygon) &&
                ((from_xy.x() == to_xy.x() && from_xy.y() == to_xy.y()) ||
                 detail::clear_of_edges(from_xy, to_xy, fp.enu_polygon) ||
                 bg::covered_by(leg, fp.enu_polygon)));
        else
          fence_matters[k] = bg::intersects(leg_box, fp.enu_box);
      }
    }
    // The volumes near the leg, found once: a sample can be inside only a volume whose box
    // meets the box of all the samples.
    near_volumes.clear();
    if (samples.count) {
      world::Box2 region{{first.p.east_m, first.p.north_m}, {first.p.east_m, first.p.north_m}};
      bg::expand(region, world::Point2{last.p.east_m, last.p.north_m});
      near_volumes = world.volumes_meeting(region);
    }
    for (std::size_t k = 0; k < samples.count; ++k) {
      const Sample smp = samples.at(k);
      if (++rep.samples > opt.max_samples) {
        violate("timeline", "the plan is too long to check", smp.p, smp.t_s, i);
        return rep;
      }
      const world::Point2 xy{smp.p.east_m, smp.p.north_m};
      if (!moved_horizontally) {
        const double de = smp.p.east_m - plan.start.east_m, dn = smp.p.north_m - plan.start.north_m;
        moved_horizontally = de * de + dn * dn > 1.0;  // farther than 1 m
      }
      const double ground = world.terrain_amsl_m(xy);
      const double agl = smp.p.alt_amsl_m - ground;
      const bool final_descent = landing && dh < 1.0;
      if (agl < -opt.tolerance_m && !final_descent)
        violate("terrain", fmt::format("{:.2f} m below the terrain", -agl), smp.p, smp.t_s, i);
      if (agl < floor - opt.tolerance_m && !final_descent && moved_horizontally &&
          st.kind != StepKind::maneuver)
        violate("min_agl", fmt::format("{:.2f} m above terrain, the floor is {:.3f} m", agl, floor),
                smp.p, smp.t_s, i);
      if (agl > ceiling + opt.tolerance_m)
        violate("max_agl",
                fmt::format("{:.2f} m above terrain, the ceiling is {:.2f} m", agl, ceiling), smp.p,
                smp.t_s, i);
      for (const auto& o : world.obstacles())
        if (smp.p.alt_amsl_m < o.top_amsl_m && bg::covered_by(xy, o.footprint.enu_box) &&
            bg::covered_by(xy, o.footprint.enu_polygon))
          violate("obstacle", fmt::format("inside obstacle {}", o.id), smp.p, smp.t_s, i);
      bool in_own = false;
      const world::FlightPoint fp{xy, smp.p.alt_amsl_m, smp.t_s};
      in_now.clear();
      for (std::size_t vi : near_volumes)
        if (world.volume_contains(vi, fp)) in_now.push_back(vi);
      for (std::size_t vi : in_now) {
        const auto& v = world.volumes()[vi];
        if (v.kind == world::VolumeKind::own_operating) {
          in_own = true;
          continue;
        }
        if (!left_start_volumes && std::binary_search(start_inside.begin(), start_inside.end(), vi))
          continue;
        // Touching a boundary does not count: the sample must be strictly inside the footprint.
        if (!bg::within(xy, v.footprint.enu_polygon) && v.footprint.shape == world::Shape::polygon)
          continue;
        violate("reserved_volume",
                fmt::format("inside {} {} while it is active", world::to_string(v.kind), v.id),
                smp.p, smp.t_s, i);
      }
      if (!left_start_volumes && moved_horizontally) {
        bool still = false;
        for (std::size_t vi : start_inside)
          if (std::binary_search(in_now.begin(), in_now.end(), vi)) still = true;
        if (!still) left_start_volumes = true;
      }
      if (has_own && !in_own && !emergency)
        violate("own_volume", "outside the own operating volume outside an emergency", smp.p,
                smp.t_s, i);
      for (std::size_t k = 0; k < world.fences().size(); ++k) {
        const auto& f = world.fences()[k];
        if (!fence_matters[k]) continue;
        if (smp.p.alt_amsl_m < f.band.lower_amsl_m || smp.p.alt_amsl_m > f.band.upper_amsl_m)
          continue;
        // A polygon's box first: outside it is outside the polygon, and most samples of a plan
        // are far from most fences. (A circle's box is the circle's, smaller than the polygon
        // drawn around it: no shortcut there.)
        const bool in_box =
            f.footprint.shape != world::Shape::polygon || bg::covered_by(xy, f.footprint.enu_box);
        const bool bad = f.inclusion ? !in_box || !bg::covered_by(xy, f.footprint.enu_polygon)
                                     : in_box && bg::within(xy, f.footprint.enu_polygon);
        if (!bad) continue;
        if (!f.requires_function.empty() && belief.available(f.requires_function)) continue;
        violate("fence",
                f.requires_function.empty()
                    ? fmt::format("violates fence {}", f.id)
                    : fmt::format("crosses fence {} without {}", f.id, f.requires_function),
                smp.p, smp.t_s, i);
      }
    }
    prev = st.position;
    prev_t = st.t_s;
  }

  // The end of the plan.
  if (plan.terminal == planning::Terminal::divert ||
      plan.terminal == planning::Terminal::land_now) {
    if (plan.steps.empty() || plan.steps.back().kind != StepKind::land) {
      violate("landing_site", "the plan does not end with a landing", prev, prev_t,
              plan.steps.empty() ? 0 : plan.steps.size() - 1);
    } else {
      const auto& last = plan.steps.back();
      const double ground =
          world.terrain_amsl_m(world::Point2{last.position.east_m, last.position.north_m});
      if (std::abs(last.position.alt_amsl_m - ground) > 1.0)
        violate("landing_site", "the landing does not end on the ground", last.position, last.t_s,
                plan.steps.size() - 1);
      if (plan.terminal == planning::Terminal::divert) {
        const auto* site = world.find_site(plan.site);
        if (!site) {
          violate("landing_site", fmt::format("unknown landing site '{}'", plan.site),
                  last.position, last.t_s, plan.steps.size() - 1);
        } else {
          if (std::hypot(site->enu.x() - last.position.east_m,
                         site->enu.y() - last.position.north_m) > 2.0)
            violate("landing_site", fmt::format("the landing is not at site {}", site->id),
                    last.position, last.t_s, plan.steps.size() - 1);
          for (const auto& v : world.volumes())
            if (v.kind == world::VolumeKind::no_fly &&
                bg::covered_by(site->enu, v.footprint.enu_polygon))
              violate("landing_site",
                      fmt::format("site {} is inside no-fly zone {}", site->id, v.id),
                      last.position, last.t_s, plan.steps.size() - 1);
        }
      }
    }
  }

  // Energy: the prognostics model over the rebuilt segments, pessimistic corner.
  const bool lands = !plan.steps.empty() && (plan.steps.back().kind == StepKind::land ||
                                             plan.terminal == planning::Terminal::mission_complete);
  if (aircraft && battery && !segments.empty()) {
    auto limits = aircraft->pessimistic_limits();
    // The hover allowance is for a missed approach at a destination; landing where the
    // aircraft is (land now) has none.
    if (plan.terminal == planning::Terminal::land_now) limits.hover_allowance_s = 0;
    auto corner = aircraft->uncertainty.corner();
    corner.start_soc_offset = 0;  // the plan's start charge already has it
    (void)hover_after_s;
    const auto run = battery->predict(segments, std::clamp(plan.start_soc_pessimistic, 0.0, 1.0),
                                      limits, corner);
    const Position& end = plan.steps.back().position;
    if (run.first_event) {
      const auto& e = *run.first_event;
      const std::string rule =
          e.kind == prognostics::EventKind::reserve ? "soc_reserve" : "battery";
      violate(rule,
              fmt::format("{} at {:.1f} s into the plan (pessimistic corner, SoC {:.3f}, {:.2f} V)",
                          prognostics::to_string(e.kind), e.t_s, e.soc_fraction, e.voltage_v),
              end, plan.start_t_s + e.t_s, std::min(e.segment, plan.steps.size() - 1));
    }
    if (plan.terminal == planning::Terminal::mission_complete) {
      if (run.end_soc_fraction < limits.touchdown_reserve_soc_fraction - 1e-9)
        violate("landing_reserve",
                fmt::format("SoC {:.3f} at the final waypoint below the landing reserve {:.3f} "
                            "(pessimistic corner)",
                            run.end_soc_fraction, limits.touchdown_reserve_soc_fraction),
                end, plan.steps.back().t_s, plan.steps.size() - 1);
    } else if (lands && run.touchdown_margin_soc < -1e-9)
      violate("landing_reserve",
              fmt::format("touchdown margin {:.3f} below zero (pessimistic corner, with the "
                          "hover allowance)",
                          run.touchdown_margin_soc),
              end, plan.steps.back().t_s, plan.steps.size() - 1);
  } else {
    for (std::size_t i = 0; i < plan.steps.size(); ++i) {
      const auto& st = plan.steps[i];
      if (!(st.soc_pessimistic >= opt.soc_reserve - 1e-9))
        violate("soc_reserve",
                fmt::format("planned pessimistic SoC {:.3f} below the reserve {:.3f}",
                            st.soc_pessimistic, opt.soc_reserve),
                st.position, st.t_s, i);
    }
    if (lands && !(plan.steps.back().soc_pessimistic >= opt.soc_landing_reserve - 1e-9))
      violate("landing_reserve", "planned touchdown SoC below the landing reserve",
              plan.steps.back().position, plan.steps.back().t_s, plan.steps.size() - 1);
  }
  std::stable_sort(rep.violations.begin(), rep.violations.end(),
                   [](const Violation& a, const Violation& b) { return a.t_s < b.t_s; });
  return rep;
}

}  // namespace

Report validate(const planning::Plan& plan, const world::World& world,
                const prognostics::Aircraft* aircraft, const fml::CompiledModel* model,
                const planning::Health* health, const planning::State* start, ValidateOptions opt) {
  std::optional<prognostics::Predictor> battery;
  if (aircraft) battery.emplace(aircraft->predictor());
  return check_plan(plan, world, aircraft, battery ? &*battery : nullptr, model, health, start,
                    opt);
}

namespace detail {

// The validator uses this before Boost's general relate (which sectionalizes, allocating, on
// every leg). "Strictly" is by a margin far above the determinant's rounding (Shewchuk's bound is
// ~3.3e-16 of its terms) and above the tolerance of Boost's own side test, which counts a point
// within rounding of an edge as on it: a point Boost calls covered may be that close outside, so
// anything this close is left to Boost.
bool clear_of_edges(const world::Point2& a, const world::Point2& b, const world::Polygon2& poly) {
  constexpr double kRelativeMargin = 1e-12;
  // Sign of orient(p, q, r) when it is certain by the margin, else 0.
  auto side = [](const world::Point2& p, const world::Point2& q, const world::Point2& r) {
    const double l = (q.x() - p.x()) * (r.y() - p.y());
    const double rt = (q.y() - p.y()) * (r.x() - p.x());
    const double det = l - rt;
    const double bound = kRelativeMargin * (std::abs(l) + std::abs(rt) + 1.0);
    return det > bound ? 1 : det < -bound ? -1 : 0;
  };
  auto one_side = [&](const world::Point2& p, const world::Point2& q, const world::Point2& r1,
                      const world::Point2& r2) {
    const int s1 = side(p, q, r1), s2 = side(p, q, r2);
    return s1 != 0 && s1 == s2;
  };
  const double lo_x = std::min(a.x(), b.x()), hi_x = std::max(a.x(), b.x());
  const double lo_y = std::min(a.y(), b.y()), hi_y = std::max(a.y(), b.y());
  auto ring_clear = [&](const auto& ring) {
    for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
      const world::Point2& c = ring[i];
      const world::Point2& d = ring[i + 1];
      if (std::max(c.x(), d.x()) < lo_x || std::min(c.x(), d.x()) > hi_x ||
          std::max(c.y(), d.y()) < lo_y || std::min(c.y(), d.y()) > hi_y)
        continue;  // the boxes are apart
      if (!one_side(a, b, c, d) && !one_side(c, d, a, b)) return false;
    }
    return true;
  };
  if (!ring_clear(poly.outer())) return false;
  for (const auto& inner : poly.inners())
    if (!ring_clear(inner)) return false;
  return true;
}

}  // namespace detail

planning::PlanChecker make_checker(const world::World& world, const prognostics::Aircraft* aircraft,
                                   const fml::CompiledModel* model, const planning::Health* health,
                                   const planning::State* start, ValidateOptions options,
                                   std::shared_ptr<const prognostics::Predictor> battery) {
  // The battery model once for every plan the checker sees (it depends on the aircraft alone).
  std::shared_ptr<const prognostics::Predictor> predictor = std::move(battery);
  if (aircraft && !predictor)
    predictor = std::make_shared<const prognostics::Predictor>(aircraft->predictor());
  return [&world, aircraft, predictor, model, health, start, options](const planning::Plan& plan) {
    std::vector<planning::Rejection> out;
    for (const auto& v :
         check_plan(plan, world, aircraft, predictor.get(), model, health, start, options)
             .violations)
      out.push_back({v.rule, v.detail, v.where, v.t_s});
    return out;
  };
}

}  // namespace haven::validation
