// The eight schemas of Table 1 (paper, Section 5.2; decision.md "Schemas"), each a small unit.
#include <algorithm>
#include <cmath>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>

#include "haven/planning/predict.hpp"
#include "haven/planning/schema.hpp"

namespace haven::planning {

namespace {

constexpr std::uint32_t kDefaultProcedureUses = 2;  // when the model sets no max_uses
// Above a restriction's floor by this much, so sensor noise does not put a transit below it.
constexpr double kTransitFloorMarginM = 0.5;

// Whether the search keeps a trace: the reasons and arguments of the candidates are for it
// alone, so without one (the untraced decision) they are not made.
bool explained(const Context& ctx) { return ctx.options.trace_cap > 0; }

// A candidate's reason for not applying: its check and text (a text or what makes it) for the
// trace; without a trace, an empty one (only the fact that it does not apply counts).
template <typename Detail>
Rejection why(const Context& ctx, std::string_view check, Detail&& detail, const Node& node) {
  if (!explained(ctx)) return Rejection{};
  std::string text;
  if constexpr (std::is_invocable_v<Detail>)
    text = detail();
  else
    text = std::string(detail);
  return Rejection{std::string(check), std::move(text), node.state.position, node.state.t_s};
}

// A candidate's argument for the trace (waypoint, site, route, …): set only when there is one.
void set_arg(const Context& ctx, std::map<std::string, std::string>& args, std::string_view key,
             std::string_view value) {
  if (explained(ctx)) args.insert_or_assign(std::string(key), std::string(value));
}

// A survey leg to `to` needs the profile's functions (FP and S fly them): why not, when one is
// lost.
std::optional<Rejection> survey_leg_refused(const Context& ctx, const Node& node,
                                            const Waypoint& to) {
  if (!to.survey) return std::nullopt;
  const auto missing = missing_survey_function(ctx, node.caps);
  if (!missing) return std::nullopt;
  return why(
      ctx, "requires_function",
      [&] { return fmt::format("the survey leg to {} needs {}, which is lost", to.id, *missing); },
      node);
}

Candidate not_applicable(std::map<std::string, std::string> args, Rejection r) {
  Candidate c;
  c.args = std::move(args);
  c.not_applicable = std::move(r);
  return c;
}

bool has_tag(const std::vector<std::string>& tags, const std::string& tag) {
  return std::find(tags.begin(), tags.end(), tag) != tags.end();
}

bool waypoint_has_tag(const Waypoint& w, const std::string& tag) {
  if (tag == "ad_allowed" && w.ad_allowed) return true;
  if (tag == "survey" && w.survey) return true;
  if (tag == "no_skip" && w.no_skip) return true;
  return has_tag(w.tags, tag);
}

// Checks requirements (modes, variables) for a spot with the given predicted values. Variables
// the planner cannot predict are not held against the procedure.
std::optional<std::string> unmet(const fml::CompiledModel& model, const fml::Requirements& req,
                                 const std::string& mode,
                                 const std::map<std::string, double>& values) {
  if (!req.modes.empty()) {
    std::size_t m = mode.empty() ? 0 : model.mode_index(mode);
    if (std::find(req.modes.begin(), req.modes.end(), m) == req.modes.end())
      return fmt::format("mode {} is not one the procedure allows",
                         mode.empty() ? "(initial)" : mode);
  }
  for (const auto& [var, range] : req.variables) {
    auto it = values.find(var);
    if (it == values.end()) continue;
    if (range.min && !(it->second >= *range.min))
      return fmt::format("{} = {:.3f}, needs ≥ {:.3f}", var, it->second, *range.min);
    if (range.max && !(it->second <= *range.max))
      return fmt::format("{} = {:.3f}, needs ≤ {:.3f}", var, it->second, *range.max);
  }
  return std::nullopt;
}

class DoneSchema final : public Schema {
 public:
  std::string_view name() const override { return "done"; }
  bool plans_flight() const override { return false; }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    if (node.next < ctx.mission.waypoints.size()) {
      emit(not_applicable({}, why(
                                  ctx, "waypoints_remain",
                                  [&] {
                                    return fmt::format("{} waypoints remain",
                                                       ctx.mission.waypoints.size() - node.next);
                                  },
                                  node)));
      return;
    }
    if (node.battery.soc_pessimistic < ctx.limits.soc_landing_reserve) {
      emit(not_applicable({}, why(
                                  ctx, "landing_reserve",
                                  [&] {
                                    return fmt::format(
                                        "pessimistic state of charge {:.3f} at the final "
                                        "waypoint, below the landing reserve {:.3f}",
                                        node.battery.soc_pessimistic,
                                        ctx.limits.soc_landing_reserve);
                                  },
                                  node)));
      return;
    }
    Candidate c;
    c.outcome.next = node.next;
    c.outcome.terminal = Terminal::mission_complete;
    emit(std::move(c));
  }
};

class FollowPlanSchema final : public Schema {
 public:
  std::string_view name() const override { return "FP"; }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    if (node.next >= ctx.mission.waypoints.size()) {
      emit(not_applicable({}, why(ctx, "no_waypoint", "no waypoint remains", node)));
      return;
    }
    const Waypoint& w = ctx.mission.waypoints[node.next];
    std::map<std::string, std::string> args;
    set_arg(ctx, args, "waypoint", w.id);
    if (auto no = survey_leg_refused(ctx, node, w)) {
      emit(not_applicable(args, std::move(*no)));
      return;
    }
    Candidate c;
    c.args = std::move(args);
    c.outcome.actions.push_back({ActionKind::go_to, w.id, w.position, w.speed_mps, w.survey});
    c.outcome.next = node.next + 1;
    c.outcome.tags_here = w.tags;
    if (w.ad_allowed && !has_tag(*c.outcome.tags_here, "ad_allowed"))
      c.outcome.tags_here->push_back("ad_allowed");
    emit(std::move(c));
  }
};

class ActiveDiagnosisSchema final : public Schema {
 public:
  std::string_view name() const override { return "AD"; }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    const auto& model = ctx.model;
    bool any_group = false;
    for (std::size_t gi = 0; gi < node.health.groups.size(); ++gi) {
      const auto& group = node.health.groups[gi];
      std::string members;
      for (std::size_t f : group.faults)
        if (f < model.faults.size()) members += (members.empty() ? "" : ",") + model.faults[f].id;
      std::map<std::string, std::string> args;
      set_arg(ctx, args, "group", members);
      const auto outcomes = member_outcomes(model, node.health, group, node.state);
      if (!impacts_differ(group, outcomes)) {
        if (emit(not_applicable(args,
                                why(ctx, "same_impacts",
                                    "the members of the group leave the same capabilities", node))))
          return;
        continue;
      }
      any_group = true;
      const fml::Procedure* proc = best_procedure(model, group);
      if (!proc) {
        if (emit(not_applicable(
                args, why(ctx, "no_procedure", "no procedure can split the group", node))))
          return;
        continue;
      }
      set_arg(ctx, args, "procedure", proc->id);
      const std::uint32_t max_uses = proc->max_uses ? proc->max_uses : kDefaultProcedureUses;
      auto flown = node.state.procedures_flown.find(proc->id);
      if (flown != node.state.procedures_flown.end() && flown->second >= max_uses) {
        if (emit(not_applicable(args, why(
                                          ctx, "repetition",
                                          [&] {
                                            return fmt::format(
                                                "{} already flown {} times (at most {})", proc->id,
                                                flown->second, max_uses);
                                          },
                                          node))))
          return;
        continue;
      }
      // The first upcoming point where the procedure's conditions hold: here, then each
      // remaining waypoint (the aircraft stops there, so its ground speed is 0).
      std::optional<std::size_t> at;  // mission index; nullopt = here
      bool found = false;
      std::string last_reason = "no upcoming point";
      const std::string& tag = proc->conditions.at_waypoint_tag.value_or("");
      auto check_spot = [&](const Position& p, const std::vector<std::string>* tags,
                            const Waypoint* w, double speed, const std::string& place) -> bool {
        if (std::find(node.ad_places.begin(), node.ad_places.end(), place) !=
            node.ad_places.end()) {
          last_reason = fmt::format("already diagnosed at {}", place);
          return false;
        }
        if (!tag.empty()) {
          bool ok = w ? waypoint_has_tag(*w, tag) : (tags && has_tag(*tags, tag));
          if (!ok) {
            last_reason = fmt::format("{} is not tagged {}", place, tag);
            return false;
          }
        }
        std::map<std::string, double> values{{"alt_agl_m", agl_m(ctx.airspace, p)},
                                             {"ground_speed_mps", speed}};
        if (!w) values["soc_fraction"] = node.state.soc_fraction;
        if (auto u = unmet(model, proc->conditions, node.state.mode, values)) {
          last_reason = fmt::format("at {}: {}", place, *u);
          return false;
        }
        return true;
      };
      // Here: the aircraft can stop where it is, so ground speed is taken as 0 once stopped.
      if (check_spot(node.state.position, &node.state.tags_here, nullptr, 0, here_place(node))) {
        found = true;
      } else {
        for (std::size_t k = node.next; k < ctx.mission.waypoints.size(); ++k) {
          const auto& w = ctx.mission.waypoints[k];
          if (check_spot(w.position, nullptr, &w, 0, w.id)) {
            at = k;
            found = true;
            break;
          }
        }
      }
      if (!found) {
        if (emit(not_applicable(args, why(ctx, "conditions", last_reason, node)))) return;
        continue;
      }
      Candidate c;
      c.args = args;
      const std::size_t worst = worst_member(group, outcomes);
      set_arg(ctx, c.args, "at", at ? ctx.mission.waypoints[*at].id : "here");
      set_arg(ctx, c.args, "worst_outcome",
              worst < model.faults.size() ? model.faults[worst].id : "");
      if (at) {
        // The way to the maneuver is flown while the ambiguity holds, so under its worst case:
        // a survey leg whose functions may be lost becomes a transit, raised to the floor the
        // worst case imposes (e.g. 9.144 m AGL if the LIDAR is the culprit). The goals on the
        // way are not claimed; the rest is planned for the worst outcome anyway.
        const bool survey_possible = !missing_survey_function(ctx, node.caps).has_value();
        const double floor_m = floor_agl_m(ctx, node.caps);
        for (std::size_t k = node.next; k <= *at; ++k) {
          const auto& w = ctx.mission.waypoints[k];
          Position target = w.position;
          const double agl = agl_m(ctx.airspace, target);
          if (std::isfinite(floor_m) && agl < floor_m + kTransitFloorMarginM)
            target.alt_amsl_m += floor_m + kTransitFloorMarginM - agl;
          c.outcome.actions.push_back(
              {ActionKind::go_to, w.id, target, w.speed_mps, w.survey && survey_possible});
        }
        c.outcome.next = *at + 1;
        c.outcome.tags_here = ctx.mission.waypoints[*at].tags;
        c.outcome.ad_place = ctx.mission.waypoints[*at].id;
      } else {
        c.outcome.next = node.next;
        c.outcome.ad_place = here_place(node);
      }
      Action m;
      m.kind = ActionKind::maneuver;
      m.label = proc->id;
      m.climb_m = proc->maneuver.climb_m;
      m.hold_s = proc->maneuver.hold_s;
      m.duration_s = proc->duration_s;
      c.outcome.actions.push_back(m);
      c.outcome.health = resolve(node.health, gi, worst);
      c.outcome.procedure = proc->id;
      c.outcome.severity = std::clamp(static_cast<int>(std::lround(proc->cost)) - 1, 0, 2);
      if (emit(std::move(c))) return;
    }
    if (!any_group && node.health.groups.empty())
      emit(not_applicable({}, why(ctx, "no_ambiguity", "no ambiguity group", node)));
  }

 private:
  static std::string here_place(const Node& node) {
    return fmt::format("here@{:.1f},{:.1f}", node.state.position.east_m,
                       node.state.position.north_m);
  }

  // The diagnosis's best-ranked procedure, else the cheapest of the model's refinements whose
  // group overlaps this one in at least two members.
  static const fml::Procedure* best_procedure(const fml::CompiledModel& model,
                                              const AmbiguityGroup& group) {
    auto find = [&](const std::string& id) -> const fml::Procedure* {
      for (const auto& r : model.refinements)
        for (const auto& p : r.procedures)
          if (p.id == id) return &p;
      return nullptr;
    };
    for (const auto& id : group.ranked_procedures)
      if (auto* p = find(id)) return p;
    const fml::Procedure* best = nullptr;
    for (const auto& r : model.refinements) {
      std::size_t overlap = 0;
      for (std::size_t f : r.group)
        if (std::find(group.faults.begin(), group.faults.end(), f) != group.faults.end()) ++overlap;
      if (overlap < 2) continue;
      for (const auto& p : r.procedures)
        if (!best || p.cost < best->cost) best = &p;
    }
    return best;
  }
};

class ReconfigureSchema final : public Schema {
 public:
  std::string_view name() const override { return "R"; }
  bool plans_flight() const override { return false; }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    const auto& model = ctx.model;
    if (model.recoveries.empty()) {
      emit(not_applicable({}, why(ctx, "no_recovery", "the model has no recovery", node)));
      return;
    }
    for (const auto& r : model.recoveries) {
      std::map<std::string, std::string> args;
      set_arg(ctx, args, "recovery", r.id);
      const bool used = has_tag(node.state.recoveries_used, r.id);
      bool triggered = false;
      for (std::size_t f : r.trigger)
        if (f < node.caps.assumed_faults.size() && node.caps.assumed_faults.test(f))
          triggered = true;
      std::optional<Rejection> no;
      if (!triggered) {
        no = why(
            ctx, "trigger", [&] { return fmt::format("no trigger fault of {} is present", r.id); },
            node);
      } else if (used) {
        no = why(
            ctx, "repetition",
            [&] { return fmt::format("{} is already in use{}", r.id, r.once ? " (once)" : ""); },
            node);
      } else if (auto u = unmet(model, r.conditions, node.state.mode,
                                {{"alt_agl_m", agl_m(ctx.airspace, node.state.position)},
                                 {"ground_speed_mps", node.state.ground_speed_mps},
                                 {"soc_fraction", node.state.soc_fraction}})) {
        no = why(ctx, "conditions", *u, node);
      }
      if (no) {
        if (emit(not_applicable(args, *no))) return;
        continue;
      }
      Candidate c;
      c.args = args;
      Action a;
      a.kind = ActionKind::reconfigure;
      a.label = r.id;
      c.outcome.actions.push_back(a);
      c.outcome.next = node.next;
      c.outcome.add_recoveries.push_back(r.id);
      if (r.result_mode && *r.result_mode < model.modes.size())
        c.outcome.mode = model.modes[*r.result_mode];
      c.outcome.severity = 1;
      if (emit(std::move(c))) return;
    }
  }
};

class ShortcutSchema final : public Schema {
 public:
  std::string_view name() const override { return "S"; }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    const auto& wps = ctx.mission.waypoints;
    if (node.next >= wps.size()) {
      emit(not_applicable({}, why(ctx, "no_waypoint", "no waypoint remains", node)));
      return;
    }
    const Waypoint& w = wps[node.next];
    std::map<std::string, std::string> args;
    set_arg(ctx, args, "skip", w.id);
    if (!ctx.mission.allow_shortcuts) {
      emit(
          not_applicable(args, why(ctx, "profile", "the mission profile forbids shortcuts", node)));
      return;
    }
    if (w.no_skip) {
      emit(not_applicable(
          args,
          why(ctx, "no_skip", [&] { return fmt::format("{} is marked no_skip", w.id); }, node)));
      return;
    }
    if (node.next + 1 >= wps.size()) {
      emit(
          not_applicable(args, why(ctx, "final", "the final destination cannot be skipped", node)));
      return;
    }
    const Waypoint& to = wps[node.next + 1];
    set_arg(ctx, args, "waypoint", to.id);
    if (auto no = survey_leg_refused(ctx, node, to)) {
      emit(not_applicable(args, std::move(*no)));
      return;
    }
    Candidate c;
    c.args = std::move(args);
    c.outcome.actions.push_back({ActionKind::go_to, to.id, to.position, to.speed_mps, to.survey});
    c.outcome.next = node.next + 2;
    c.outcome.tags_here = to.tags;
    c.outcome.severity = 1;
    c.outcome.goals_lost = 1;
    emit(std::move(c));
  }
};

class DivertSchema final : public Schema {
 public:
  static constexpr int kSeverity = 2;  // Table 1
  std::string_view name() const override { return "DA"; }
  std::optional<Prospect> prospect() const override {
    return Prospect{Terminal::divert, kSeverity};
  }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    const auto sites = ctx.airspace.landing_sites(node.state.position);
    if (sites.empty()) {
      emit(not_applicable({}, why(ctx, "no_site", "no landing site in the database", node)));
      return;
    }
    double cruise =
        ctx.options.cruise_agl_m > 0 ? ctx.options.cruise_agl_m : ctx.limits.transit_agl_m;
    cruise = std::max(cruise, floor_agl_m(ctx, node.caps) + 1.0);
    cruise = std::min(cruise, ceiling_agl_m(ctx, node.caps));
    for (const auto& site : sites) {
      std::map<std::string, std::string> args;
      set_arg(ctx, args, "site", site.id);
      if (!site.usable) {
        if (emit(not_applicable(args, why(ctx, "site_unusable", site.unusable_reason, node))))
          return;
        continue;
      }
      // Requirements flowing backwards: a route is at least as long as the straight line.
      const double need =
          ctx.energy.min_soc_for_distance(
              site.distance_m, effective_speed_mps(ctx, node.caps, ctx.limits.max_speed_mps)) +
          ctx.limits.soc_landing_reserve;
      if (node.battery.soc_pessimistic < need) {
        if (emit(not_applicable(args,
                                why(
                                    ctx, "energy_to_land",
                                    [&] {
                                      return fmt::format(
                                          "needs pessimistic state of charge ≥ {:.3f} to reach {}, "
                                          "has {:.3f}",
                                          need, site.id, node.battery.soc_pessimistic);
                                    },
                                    node))))
          return;
        continue;
      }
      // Routes are pulled one at a time: the router searches for an alternative only when the
      // search still wants candidates for this site (best mode, or every earlier one rejected).
      auto routes = ctx.airspace.routes(site, node.state.position, node.state.t_s, cruise);
      std::size_t offered = 0;
      for (; offered < ctx.options.max_routes_per_site; ++offered) {
        auto route = routes->next();
        if (!route) break;
        Candidate c;
        c.args = args;
        set_arg(ctx, c.args, "route", route->id);
        if (route->points.empty()) {
          c.not_applicable = why(ctx, "no_route", "empty route", node);
          if (emit(std::move(c))) return;
          continue;
        }
        // Climb (or descend) to the route's height over the current spot first when the
        // aircraft is outside the band; then the route; then the landing.
        c.outcome.actions.reserve(route->points.size() + 1);
        for (const auto& p : route->points)
          c.outcome.actions.push_back({ActionKind::go_to, route->id, p, 0, false});
        Action land;
        land.kind = ActionKind::land;
        land.label = site.id;
        c.outcome.actions.push_back(land);
        c.outcome.terminal = Terminal::divert;
        c.outcome.emergency = true;
        c.outcome.severity = kSeverity;
        c.outcome.next = node.next;
        c.outcome.site = site.id;
        c.outcome.route = route->id;
        if (emit(std::move(c))) return;
      }
      if (offered == 0 &&
          emit(not_applicable(
              args, why(
                        ctx, "no_route",
                        [&] { return fmt::format("no route to {} avoids the keep-outs", site.id); },
                        node))))
        return;
    }
  }
};

class LandNowSchema final : public Schema {
 public:
  static constexpr int kSeverity = 3;  // Table 1
  std::string_view name() const override { return "LI"; }
  bool plans_flight() const override { return false; }
  bool root_only() const override { return true; }
  std::optional<Prospect> prospect() const override {
    return Prospect{Terminal::land_now, kSeverity};
  }
  void expand(const Context& ctx, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    // The spot below first, then spots on rings around it, nearest first.
    static constexpr double kRadii[] = {15.0, 30.0, 60.0};
    static constexpr int kDirections = 8;
    auto make = [&](double de, double dn, const std::string& id) {
      Candidate c;
      set_arg(ctx, c.args, "spot", id);
      const Position& p = node.state.position;
      if (de != 0 || dn != 0) {
        Position q{p.east_m + de, p.north_m + dn, p.alt_amsl_m};
        c.outcome.actions.push_back({ActionKind::go_to, id, q, 0, false});
      }
      Action land;
      land.kind = ActionKind::land;
      land.label = id;
      c.outcome.actions.push_back(land);
      c.outcome.terminal = Terminal::land_now;
      c.outcome.emergency = true;
      c.outcome.severity = kSeverity;
      c.outcome.next = node.next;
      c.outcome.site = id;
      return c;
    };
    if (emit(make(0, 0, "below"))) return;
    for (double r : kRadii) {
      for (int k = 0; k < kDirections; ++k) {
        const double a = 2 * M_PI * k / kDirections;
        const double de = std::round(r * std::sin(a) * 1000) / 1000;
        const double dn = std::round(r * std::cos(a) * 1000) / 1000;
        if (emit(make(de, dn, fmt::format("r{:.0f}@{}deg", r, 45 * k)))) return;
      }
    }
  }
};

class ParachuteSchema final : public Schema {
 public:
  static constexpr int kSeverity = 4;  // Table 1
  std::string_view name() const override { return "P"; }
  bool plans_flight() const override { return false; }
  bool root_only() const override { return true; }
  std::optional<Prospect> prospect() const override {
    return Prospect{Terminal::parachute, kSeverity};
  }
  void expand(const Context&, const Node& node,
              const std::function<bool(Candidate&&)>& emit) const override {
    Candidate c;
    Action a;
    a.kind = ActionKind::deploy;
    a.label = "parachute";
    c.outcome.actions.push_back(a);
    c.outcome.terminal = Terminal::parachute;
    c.outcome.emergency = true;
    c.outcome.severity = kSeverity;
    c.outcome.next = node.next;
    emit(std::move(c));
  }
};

}  // namespace

std::optional<std::string> missing_survey_function(const Context& ctx, const Capabilities& caps) {
  for (const auto& id : ctx.mission.survey_functions) {
    std::size_t fn = ctx.model.function_index(id);
    if (fn == fml::kNone || !caps.has(fn)) return id;
  }
  return std::nullopt;
}

void SchemaSet::insert_before(std::string_view before, std::unique_ptr<Schema> schema) {
  auto it = std::find_if(schemas_.begin(), schemas_.end(),
                         [&](const auto& s) { return s->name() == before; });
  schemas_.insert(it, std::move(schema));
}

std::unique_ptr<Schema> make_done_schema() { return std::make_unique<DoneSchema>(); }
std::unique_ptr<Schema> make_follow_plan_schema() { return std::make_unique<FollowPlanSchema>(); }
std::unique_ptr<Schema> make_active_diagnosis_schema() {
  return std::make_unique<ActiveDiagnosisSchema>();
}
std::unique_ptr<Schema> make_reconfigure_schema() { return std::make_unique<ReconfigureSchema>(); }
std::unique_ptr<Schema> make_shortcut_schema() { return std::make_unique<ShortcutSchema>(); }
std::unique_ptr<Schema> make_divert_schema() { return std::make_unique<DivertSchema>(); }
std::unique_ptr<Schema> make_land_now_schema() { return std::make_unique<LandNowSchema>(); }
std::unique_ptr<Schema> make_parachute_schema() { return std::make_unique<ParachuteSchema>(); }

SchemaSet table1_schemas() {
  SchemaSet set;
  set.add(make_done_schema());
  set.add(make_follow_plan_schema());
  set.add(make_active_diagnosis_schema());
  set.add(make_reconfigure_schema());
  set.add(make_shortcut_schema());
  set.add(make_divert_schema());
  set.add(make_land_now_schema());
  set.add(make_parachute_schema());
  return set;
}

}  // namespace haven::planning
