#include "haven/planning/predict.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <fmt/format.h>

namespace haven::planning {

namespace {

constexpr double kTerrainClearanceM = 0.5;  // below this the leg touches the ground

Rejection reject(std::string check, std::string detail, const Position& where, double t_s) {
  return Rejection{std::move(check), std::move(detail), where, t_s};
}

// Interpolated time of a point along a leg (by horizontal, else vertical progress).
double time_at(const Leg& leg, const Position& p) {
  double dh = std::hypot(leg.to.east_m - leg.from.east_m, leg.to.north_m - leg.from.north_m);
  double s = 0;
  if (dh > 1e-9) {
    s = std::hypot(p.east_m - leg.from.east_m, p.north_m - leg.from.north_m) / dh;
  } else if (std::abs(leg.to.alt_amsl_m - leg.from.alt_amsl_m) > 1e-9) {
    s = (p.alt_amsl_m - leg.from.alt_amsl_m) / (leg.to.alt_amsl_m - leg.from.alt_amsl_m);
  }
  s = std::clamp(s, 0.0, 1.0);
  return leg.t0_s + (leg.t1_s - leg.t0_s) * s;
}

}  // namespace

double agl_m(const Airspace& airspace, const Position& p) {
  return p.alt_amsl_m - airspace.terrain_amsl_m(p.east_m, p.north_m);
}

double effective_speed_mps(const Context& ctx, const Capabilities& caps, double requested_mps) {
  double v = requested_mps > 0 && std::isfinite(requested_mps) ? requested_mps
                                                               : ctx.limits.cruise_speed_mps;
  v = std::min({v, ctx.limits.max_speed_mps, caps.max_of("ground_speed_mps"),
                caps.max_of("speed_mps"), caps.max_of("airspeed_mps")});
  return v;
}

double effective_climb_mps(const Context& ctx, const Capabilities& caps) {
  return std::min(ctx.limits.max_climb_mps, caps.max_of("climb_rate_mps"));
}

double effective_descent_mps(const Context& ctx, const Capabilities& caps) {
  return std::min(ctx.limits.max_descent_mps, caps.max_of("descent_rate_mps"));
}

double floor_agl_m(const Context& ctx, const Capabilities& caps) {
  return std::max(ctx.limits.min_agl_m, caps.min_of("alt_agl_m"));
}

double ceiling_agl_m(const Context& ctx, const Capabilities& caps) {
  return std::min(ctx.limits.max_agl_m, caps.max_of("alt_agl_m"));
}

namespace {

// What is_safe reads of a node: its capabilities, the volumes it may leave, and the time it is
// at (for a leg that is not a number). predict_forward calls it with the node it starts from,
// whose capabilities and exempt volumes hold for the whole prediction, and the time reached.
struct LegContext {
  const Capabilities& caps;
  const std::vector<std::string>& exempt_volumes;
  double t_s;
};

std::optional<Rejection> check_leg(const Context& ctx, const LegContext& node, const Leg& leg,
                                   const LegFlags& flags) {
  if (!finite(leg.from) || !finite(leg.to) || !std::isfinite(leg.t0_s) || !std::isfinite(leg.t1_s))
    return reject("invalid", "non-finite position or time", leg.from, node.t_s);
  const auto& air = ctx.airspace;
  const auto profile = air.terrain_along(leg);
  if (!flags.lift_floor) {
    const double floor = floor_agl_m(ctx, node.caps);
    if (profile.min_agl_m < floor - 1e-6)
      return reject(
          "min_agl",
          fmt::format("{:.2f} m above terrain, the floor is {:.3f} m", profile.min_agl_m, floor),
          profile.min_at, time_at(leg, profile.min_at));
  } else if (!flags.landing && profile.min_agl_m < kTerrainClearanceM &&
             agl_m(air, leg.from) >= kTerrainClearanceM) {
    return reject("terrain", fmt::format("{:.2f} m above terrain", profile.min_agl_m),
                  profile.min_at, time_at(leg, profile.min_at));
  }
  const double ceiling = ceiling_agl_m(ctx, node.caps);
  if (profile.max_agl_m > ceiling + 1e-6)
    return reject(
        "max_agl",
        fmt::format("{:.2f} m above terrain, the ceiling is {:.2f} m", profile.max_agl_m, ceiling),
        profile.max_at, time_at(leg, profile.max_at));
  if (auto hit = air.first_obstacle(leg))
    return reject("obstacle", fmt::format("obstacle {} not cleared", hit->id), hit->where,
                  hit->t_s);
  static const std::vector<std::string> kNoExempt;
  if (auto hit =
          air.first_foreign_volume(leg, flags.exempt_volumes ? node.exempt_volumes : kNoExempt))
    return reject("reserved_volume", fmt::format("enters volume {} while it is active", hit->id),
                  hit->where, hit->t_s);
  if (!flags.emergency) {
    if (auto hit = air.leaves_own_volume(leg))
      return reject("own_volume", "leaves the own operating volume outside an emergency",
                    hit->where, hit->t_s);
  }
  for (const auto& crossing : air.fence_crossings(leg)) {
    if (crossing.exclusion)
      return reject("fence", fmt::format("crosses exclusion fence {}", crossing.id), crossing.where,
                    crossing.t_s);
    if (!crossing.requires_function.empty()) {
      std::size_t fn = ctx.model.function_index(crossing.requires_function);
      if (fn == fml::kNone || !node.caps.has(fn))
        return reject("fence",
                      fmt::format("crossing fence {} needs {}, which is not available", crossing.id,
                                  crossing.requires_function),
                      crossing.where, crossing.t_s);
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<Rejection> is_safe(const Context& ctx, const Node& node, const Leg& leg,
                                 const LegFlags& flags) {
  return check_leg(ctx, {node.caps, node.exempt_volumes, node.state.t_s}, leg, flags);
}

namespace {

// Where a flight stands: what every leg moves on.
struct Flight {
  Position position;
  double t_s = 0;
  double ground_speed_mps = 0;
  Battery battery;
};

// The one flight of an outcome's actions behind predict_forward (kFull: every check, both
// battery runs, the steps) and pessimistic_end (only the legs' geometry and the pessimistic
// run): the same legs in the same order from the same numbers, so both reach the same time and
// pessimistic charge. `Out` is Prediction (kFull) or Flight.
template <bool kFull, class Out>
std::expected<Out, Rejection> fly_outcome(
    const Context& ctx, const Node& node, const Outcome& outcome, std::string_view schema,
    std::conditional_t<kFull, ClimbOutMemo*, const ClimbOutMemo*> climb_out,
    std::conditional_t<kFull, const PessimisticTape*, PessimisticTape*> tape) {
  Out out;
  std::size_t replayed = 0;  // kFull: the tape's entries used so far
  Flight f{node.state.position, node.state.t_s, node.state.ground_speed_mps, node.battery};
  // X' is the node with what the actions change; its capabilities are the search's to compute
  // (for a node it expands), and its health is only needed when the plan goes on: neither is
  // copied here. During the prediction the capabilities and exempt volumes are the node's.
  if constexpr (kFull) {
    out.node = node.successor_base();
    // A step per action and one more for a climb out (likewise the positions flown).
    out.steps.reserve(outcome.actions.size() + 1);
    out.polyline.reserve(outcome.actions.size() + 2);
    out.polyline.push_back(node.state.position);
  }
  const Capabilities& caps = node.caps;
  auto leg_context = [&] { return LegContext{caps, node.exempt_volumes, f.t_s}; };
  bool first_leg = true;
  const bool escaping = node.root && !node.exempt_volumes.empty();

  auto energy_check = [&](const SegmentEnergy& e, const Position& where,
                          double t0) -> std::optional<Rejection> {
    if (e.event) return reject("battery", *e.event, where, t0 + e.event_t_s);
    if (e.min_soc_pessimistic < ctx.limits.soc_reserve - 1e-12)
      return reject("soc_reserve",
                    fmt::format("pessimistic state of charge {:.3f} below the reserve {:.3f}",
                                e.min_soc_pessimistic, ctx.limits.soc_reserve),
                    where, t0 + e.duration_s);
    return std::nullopt;
  };
  // The battery over one segment: both runs with their checks (kFull), else the pessimistic
  // charge alone. Moves f.battery; returns the model's duration of the segment.
  auto drain = [&](double dh, double v_h, double dz, double v_z, double hover_after_s,
                   const Position& where) -> std::expected<double, Rejection> {
    auto inputs = [&] {
      return std::array<double, 6>{f.battery.soc_pessimistic, dh, v_h, dz, v_z, hover_after_s};
    };
    if constexpr (kFull) {
      const PessimisticLeg* known = tape && replayed < tape->size() ? &(*tape)[replayed] : nullptr;
      if (known && known->inputs == inputs())
        ++replayed;
      else
        known = nullptr;
      const auto e =
          known ? ctx.energy.fly_with(f.battery, dh, v_h, dz, v_z, hover_after_s, known->energy)
                : ctx.energy.fly(f.battery, dh, v_h, dz, v_z, hover_after_s);
      if (auto r = energy_check(e, where, f.t_s)) return std::unexpected(*r);
      f.battery = e.end;
      return e.duration_s;
    } else {
      (void)where;
      auto e = ctx.energy.fly_pessimistic(f.battery, dh, v_h, dz, v_z, hover_after_s);
      const double duration_s = e.duration_s;
      const double soc = e.soc_pessimistic;
      if (tape) tape->push_back({inputs(), std::move(e)});  // from the start of the segment
      f.battery.soc_pessimistic = soc;
      return duration_s;
    }
  };
  auto push_step = [&](StepKind kind, const Action& a, double speed) {
    if constexpr (kFull) {
      Step s;
      s.kind = kind;
      s.schema = std::string(schema);
      s.label = a.label;
      s.position = f.position;
      s.speed_mps = speed;
      s.t_s = f.t_s;
      s.alt_agl_m = agl_m(ctx.airspace, f.position);
      s.soc_fraction = f.battery.soc_nominal;
      s.soc_pessimistic = f.battery.soc_pessimistic;
      s.emergency = outcome.emergency;
      s.survey = a.survey;
      out.steps.push_back(std::move(s));
    } else {
      (void)kind, (void)a, (void)speed, (void)schema;
    }
  };
  // Flies a straight segment (with the checks) and moves the flight to its end.
  auto fly = [&](const Position& to, double speed_req, LegFlags flags,
                 double hover_after_s) -> std::optional<Rejection> {
    const Position from = f.position;
    if (!finite(to)) return reject("invalid", "non-finite target", from, f.t_s);
    const double dh = std::hypot(to.east_m - from.east_m, to.north_m - from.north_m);
    const double dz = to.alt_amsl_m - from.alt_amsl_m;
    const double v = effective_speed_mps(ctx, caps, speed_req);
    const double vz = dz >= 0 ? effective_climb_mps(ctx, caps) : effective_descent_mps(ctx, caps);
    if (dh > 1e-9 && !(v > 0)) return reject("speed", "no positive speed is allowed", from, f.t_s);
    if (std::abs(dz) > 1e-9 && !(vz > 0))
      return reject("climb", "no vertical rate is allowed", from, f.t_s);
    const double t_h = dh > 1e-9 ? dh / v : 0;
    const double t_v = std::abs(dz) > 1e-9 ? std::abs(dz) / vz : 0;
    const double dur = std::max(t_h, t_v);
    // Horizontal speed is what is left when the climb dominates (limits hold on both axes).
    const double v_h = dur > 0 ? dh / dur : 0;
    const double v_z = dur > 0 ? std::abs(dz) / dur : 0;
    if constexpr (kFull) {
      Leg leg{from, to, f.t_s, f.t_s + dur};
      if (auto r = check_leg(ctx, leg_context(), leg, flags)) return r;
    } else {
      (void)flags, (void)leg_context;
    }
    const auto e_duration_s = drain(dh, v_h, dz, v_z, hover_after_s, to);
    if (!e_duration_s) return e_duration_s.error();
    f.position = to;
    f.t_s += *e_duration_s > dur ? *e_duration_s : dur + hover_after_s;
    f.ground_speed_mps = v_h;
    if constexpr (kFull) out.polyline.push_back(to);
    return std::nullopt;
  };

  for (const auto& a : outcome.actions) {
    LegFlags flags{outcome.emergency, false, escaping && first_leg, false};
    switch (a.kind) {
      case ActionKind::go_to:
      case ActionKind::climb_to: {
        // Below the height floor (a bad start, or a floor raised by a new diagnosis): leave by
        // the shortest way, straight up to the floor; then every leg obeys every check.
        if (first_leg) {
          const double floor = floor_agl_m(ctx, caps);
          const double here_agl = agl_m(ctx.airspace, f.position);
          if (std::isfinite(floor) && here_agl < floor - 1e-6) {
            Position up = f.position;
            up.alt_amsl_m += floor - here_agl + 0.5;
            LegFlags climb{outcome.emergency, true, escaping, false};
            auto* memo = climb_out ? &climb_out->by_emergency[outcome.emergency ? 1 : 0] : nullptr;
            if (memo && *memo) {
              if ((*memo)->rejection) return std::unexpected(*(*memo)->rejection);
              // Only what `fly` changes: the node's own fields (mode, tags, …) stay this
              // candidate's.
              f = {(*memo)->position, (*memo)->t_s, (*memo)->ground_speed_mps, (*memo)->battery};
              if constexpr (kFull) out.polyline.push_back(f.position);
            } else {
              auto r = fly(up, 0, climb, 0);
              // The memo holds a checked climb: only the full prediction fills it.
              if constexpr (kFull) {
                if (memo) {
                  memo->emplace();
                  (*memo)->rejection = r;
                  (*memo)->position = f.position;
                  (*memo)->t_s = f.t_s;
                  (*memo)->ground_speed_mps = f.ground_speed_mps;
                  (*memo)->battery = f.battery;
                }
              }
              if (r) return std::unexpected(*r);
            }
            Action climb_out_action;
            climb_out_action.kind = ActionKind::climb_to;
            climb_out_action.label = "climb_out";
            push_step(StepKind::go_to, climb_out_action, 0);
            // A start inside a foreign volume still leaves it on the next leg; the floor
            // holds again.
            flags.lift_floor = false;
          }
        }
        if (auto r = fly(a.target, a.speed_mps, flags, 0)) return std::unexpected(*r);
        push_step(StepKind::go_to, a, f.ground_speed_mps);
        first_leg = false;
        break;
      }
      case ActionKind::maneuver: {
        // Climb by climb_m, hold, come back (the executive flies it at the current spot).
        const Position start = f.position;
        Position top = start;
        top.alt_amsl_m += a.climb_m;
        const double vz = effective_climb_mps(ctx, caps);
        const double vd = effective_descent_mps(ctx, caps);
        if (a.climb_m > 0 && !(vz > 0 && vd > 0))
          return std::unexpected(reject("climb", "the maneuver needs a climb", start, f.t_s));
        const double t_up = a.climb_m > 0 ? a.climb_m / vz : 0;
        const double t_down = a.climb_m > 0 ? a.climb_m / vd : 0;
        const double hold = std::max(a.hold_s, a.duration_s - t_up - t_down);
        if constexpr (kFull) {
          Leg up{start, top, f.t_s, f.t_s + t_up + hold};
          // A vertical climb never brings the aircraft nearer the ground: the floor is not
          // applied, terrain clearance and the ceiling are.
          LegFlags mflags{outcome.emergency, true, false, false};
          if (auto r = check_leg(ctx, leg_context(), up, mflags)) return std::unexpected(*r);
        }
        const double t0_s = f.t_s;
        if (auto e1 = drain(0, 0, a.climb_m, a.climb_m > 0 ? vz : 0, hold, top); !e1)
          return std::unexpected(e1.error());
        f.t_s = t0_s + t_up + hold;  // the descent's events are timed from the top
        if (auto e2 = drain(0, 0, -a.climb_m, a.climb_m > 0 ? vd : 0, 0, start); !e2)
          return std::unexpected(e2.error());
        f.t_s = t0_s + (t_up + hold + t_down);
        f.ground_speed_mps = 0;
        push_step(StepKind::maneuver, a, 0);
        if constexpr (kFull) out.steps.back().maneuver_climb_m = a.climb_m;
        first_leg = false;
        break;
      }
      case ActionKind::reconfigure: push_step(StepKind::reconfigure, a, f.ground_speed_mps); break;
      case ActionKind::land: {
        // Hover allowance for a missed approach first, then the descent to the ground. Landing
        // where the aircraft is (LI) has no approach to miss, so no allowance.
        Position ground = f.position;
        ground.alt_amsl_m = ctx.airspace.terrain_amsl_m(ground.east_m, ground.north_m);
        if (!std::isfinite(ground.alt_amsl_m))
          return std::unexpected(
              reject("terrain", "no terrain height at the landing spot", f.position, f.t_s));
        LegFlags lflags{outcome.emergency, true, escaping && first_leg, true};
        if (auto r = fly(ground, 0, lflags, 0)) return std::unexpected(*r);
        if constexpr (kFull) {
          const double hover =
              outcome.terminal == Terminal::land_now ? 0.0 : ctx.limits.landing_hover_s;
          const double touchdown_soc =
              ctx.energy.fly_pessimistic(f.battery, 0, 0, 0, 0, hover).soc_pessimistic;
          if (touchdown_soc < ctx.limits.soc_landing_reserve - 1e-12)
            return std::unexpected(
                reject("landing_reserve",
                       fmt::format("pessimistic state of charge {:.3f} at touchdown (with {:.0f} s "
                                   "hover allowance) below the landing reserve {:.3f}",
                                   touchdown_soc, hover, ctx.limits.soc_landing_reserve),
                       ground, f.t_s));
        }
        f.ground_speed_mps = 0;
        push_step(StepKind::land, a, 0);
        first_leg = false;
        break;
      }
      case ActionKind::deploy:
        f.ground_speed_mps = 0;
        push_step(StepKind::deploy, a, 0);
        break;
    }
  }
  if constexpr (!kFull) {
    out = f;
  } else {
    Node& x = out.node;
    x.state.position = f.position;
    x.state.t_s = f.t_s;
    x.state.ground_speed_mps = f.ground_speed_mps;
    x.battery = f.battery;
    x.root = false;
    x.exempt_volumes.clear();  // only the first leg out of a start inside a volume is exempt
    x.below_floor = false;
    x.next = outcome.next;
    x.severity += outcome.severity;
    x.goals_lost += outcome.goals_lost;
    x.depth += 1;
    if (!outcome.terminal) x.health = outcome.health ? *outcome.health : node.health;
    for (const auto& r : outcome.add_recoveries) x.state.recoveries_used.push_back(r);
    if (outcome.mode) x.state.mode = *outcome.mode;
    if (outcome.procedure) x.state.procedures_flown[*outcome.procedure] += 1;
    if (outcome.ad_place) x.ad_places.push_back(*outcome.ad_place);
    if (outcome.tags_here) x.state.tags_here = *outcome.tags_here;
    x.state.soc_fraction = x.battery.soc_nominal;
  }
  return out;
}

}  // namespace

std::expected<Prediction, Rejection> predict_forward(const Context& ctx, const Node& node,
                                                     const Outcome& outcome,
                                                     std::string_view schema,
                                                     ClimbOutMemo* climb_out,
                                                     const PessimisticTape* tape) {
  return fly_outcome<true, Prediction>(ctx, node, outcome, schema, climb_out, tape);
}

std::optional<FlightEnd> pessimistic_end(const Context& ctx, const Node& node,
                                         const Outcome& outcome, const ClimbOutMemo* climb_out,
                                         PessimisticTape* tape) {
  if (tape) tape->clear();
  auto end = fly_outcome<false, Flight>(ctx, node, outcome, {}, climb_out, tape);
  if (!end) return std::nullopt;
  return FlightEnd{end->t_s, end->battery.soc_pessimistic};
}

}  // namespace haven::planning
