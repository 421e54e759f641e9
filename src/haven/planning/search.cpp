#include "haven/planning/search.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "haven/planning/predict.hpp"

namespace haven::planning {

namespace {

class Search {
 public:
  Search(const Problem& problem, const Options& options, const SchemaSet& schemas)
      : problem_(problem),
        options_(options),
        schemas_(schemas),
        ctx_{problem.model,  problem.mission, problem.airspace,
             problem.energy, problem.limits,  options} {
    max_depth_ = options.max_depth ? options.max_depth : problem.mission.waypoints.size() + 8;
    sites_ = problem.airspace.landing_sites(problem.state.position);
    // A trace explains every candidate, each with its verdict; without one (on board), best mode
    // also skips what provably cannot beat the best plan so far (`hopeless`). Same plan either
    // way: a property test compares them on random worlds.
    skip_hopeless_ = options.mode == SearchMode::best && options.trace_cap == 0;
    // Likewise, without a trace an incumbent is validated only when something depends on it
    // (`settle`): one that a better plan replaces first is never checked.
    lazy_checks_ = skip_hopeless_ && static_cast<bool>(options.checker);
  }

  Decision run() {
    Decision d;
    root_ = root_node(problem_);
    const Node& root = *root_;
    root_diagnoses_ = node_diagnoses(root);
    record_root();
    expand(root, 0);
    settle();
    if (best_) {
      d.status = timed_out_ ? SearchStatus::best_so_far : SearchStatus::found;
      if (best_->terminal == Terminal::parachute && !timed_out_)
        d.status = SearchStatus::infeasible;
      d.plan = std::move(*best_);  // the search is over: nothing reads the best plan again
      mark_chosen();
    } else {
      // The guaranteed fallback: LI, then P, at the root, whatever the budget says.
      fallback_ = true;
      stop_ = false;
      ClimbOutMemo climb_out;
      for (const auto& s : schemas_.schemas()) {
        if (s->name() != "LI" && s->name() != "P") continue;
        try_schema(*s, root, 0, climb_out);
        if (best_) break;
      }
      if (!best_) {
        // P outside any schema set: deploy here.
        Plan p;
        p.terminal = Terminal::parachute;
        p.severity = 4;
        p.schemas = {"P"};
        Step s;
        s.kind = StepKind::deploy;
        s.schema = "P";
        s.label = "parachute";
        s.position = root.state.position;
        s.t_s = root.state.t_s;
        s.soc_fraction = root.battery.soc_nominal;
        s.soc_pessimistic = root.battery.soc_pessimistic;
        s.emergency = true;
        p.steps.push_back(s);
        p.start = root.state.position;
        p.start_t_s = root.state.t_s;
        p.start_soc = root.battery.soc_nominal;
        p.start_soc_pessimistic = root.battery.soc_pessimistic;
        p.validated = true;
        best_ = std::move(p);
      }
      d.plan = std::move(*best_);
      d.status = timed_out_ ? SearchStatus::timeout : SearchStatus::infeasible;
      mark_chosen();
    }
    d.trace = std::move(trace_);
    d.trace.expanded = evaluated_;
    d.validator_rejections = validator_rejections_;
    return d;
  }

 private:
  bool out_of_budget() {
    if (fallback_) return false;
    if (evaluated_ >= options_.budget.max_nodes) return true;
    if (options_.budget.now_s && options_.budget.now_s() >= options_.budget.deadline_s) return true;
    return false;
  }

  void record_root() {
    TraceNode n;
    n.id = 0;
    n.parent = 0;
    n.schema = "root";
    n.verdict = Verdict::accepted;
    trace_.nodes.push_back(std::move(n));
    next_id_ = 1;
  }

  std::size_t record(std::size_t parent, int depth, std::string_view schema,
                     const std::map<std::string, std::string>& args) {
    const std::size_t id = next_id_++;
    // The trace keeps the first nodes up to its cap, in id order, and never drops one: node id
    // is trace_.nodes[id] while it fits, and no node after the first that did not fit is kept.
    if (trace_.nodes.size() < options_.trace_cap && trace_.nodes.size() == id) {
      TraceNode n;
      n.id = id;
      n.parent = parent;
      n.depth = depth;
      n.schema = std::string(schema);
      n.args = args;
      trace_.nodes.push_back(std::move(n));
    } else {
      trace_.truncated = true;
    }
    trace_.max_depth = std::max<std::size_t>(trace_.max_depth, static_cast<std::size_t>(depth));
    return id;
  }

  TraceNode* node_of(std::size_t id) {
    return id < trace_.nodes.size() ? &trace_.nodes[id] : nullptr;
  }

  void set_verdict(std::size_t id, Verdict v, std::optional<Rejection> r = std::nullopt) {
    if (auto* n = node_of(id)) {
      n->verdict = v;
      n->rejection = std::move(r);
    }
  }

  // Lower bound on any plan completing `outcome` from `node` (best mode's bound): true when it
  // cannot beat the best plan so far.
  bool cannot_beat(const Node& node, const Outcome& outcome) {
    // Against the newest unchecked incumbent first: a plan it cannot prune cannot be pruned by
    // any plan it was better than (the bound compares whole numbers only).
    if (!pending_.empty()) {
      if (!cannot_beat(node, outcome, pending_.back().plan)) return false;
      settle();
    }
    return best_ && cannot_beat(node, outcome, *best_);
  }
  bool cannot_beat(const Node& node, const Outcome& outcome, const Plan& incumbent) const {
    const int rank = outcome.terminal ? static_cast<int>(*outcome.terminal) : 0;
    const int goals = rank == 0 ? node.goals_lost + outcome.goals_lost : 0;
    const int diag_ub = node_diagnoses(node) + (outcome.procedure ? 1 : 0) +
                        static_cast<int>(outcome.health ? outcome.health->groups.size()
                                                        : node.health.groups.size());
    const int sev = node.severity + outcome.severity;
    const int best_rank = static_cast<int>(incumbent.terminal);
    auto lb = std::make_tuple(rank, goals, -diag_ub, sev);
    auto bk = std::make_tuple(best_rank, best_rank == 0 ? incumbent.goals_lost : 0,
                              -incumbent.diagnoses, incumbent.severity);
    return lb > bk;
  }

  // Best mode without a trace: true when no plan ending with a candidate of class `terminal` that
  // adds `severity` at `node` can beat the best plan so far. The plan order (plan.hpp, `better`)
  // starts with class, goals lost, diagnoses and severity, all exact for a candidate that ends
  // the plan; so a worse start is enough. On a tie there, the outcome's legs (when given) bound
  // the rest: they fly at least their horizontal length at no more than their commanded speed,
  // so the energy margin is at most the charge minus what EnergyModel::min_soc_for_distance says
  // that distance needs (it never exceeds what `fly` uses, and adds up over legs), and the time
  // at least length / speed. Where that bound leaves it open, the candidate's exact margin and
  // time decide: its flight in the pessimistic corner alone (`pessimistic_end`, without the
  // checks and the nominal run, a fraction of the full prediction) ends where the full
  // prediction would, whenever that one passes. A candidate at the same place in the order is
  // skipped too: only a strictly better plan replaces the best one.
  bool hopeless(const Node& node, Terminal terminal, int severity, const Outcome* outcome,
                const ClimbOutMemo* climb_out = nullptr) {
    if (!skip_hopeless_ || fallback_) return false;
    Exact exact;  // computed at most once, by the first comparison that needs it
    // Against the newest unchecked incumbent first: with finite figures the bound is the plan
    // order, so what it cannot prune no worse plan prunes either.
    if (!pending_.empty()) {
      if (finite_figures(pending_.back().plan) &&
          !hopeless(node, terminal, severity, outcome, climb_out, pending_.back().plan, exact))
        return false;
      settle();
    }
    return best_ && hopeless(node, terminal, severity, outcome, climb_out, *best_, exact);
  }
  // The exact end of a candidate's flight: not asked yet, or asked (nullopt: it cannot be flown).
  using Exact = std::optional<std::optional<FlightEnd>>;
  bool hopeless(const Node& node, Terminal terminal, int severity, const Outcome* outcome,
                const ClimbOutMemo* climb_out, const Plan& incumbent, Exact& exact) {
    const Plan* best = &incumbent;
    const int rank = static_cast<int>(terminal);
    const int goals = rank == 0 ? node.goals_lost + (outcome ? outcome->goals_lost : 0) : 0;
    const int diagnoses =
        node_diagnoses(node) - root_diagnoses_ + (outcome && outcome->procedure ? 1 : 0);
    const auto start = std::make_tuple(rank, goals, -diagnoses, node.severity + severity);
    const int best_rank = static_cast<int>(best->terminal);
    const auto best_start = std::make_tuple(best_rank, best_rank == 0 ? best->goals_lost : 0,
                                            -best->diagnoses, best->severity);
    if (start != best_start) return start > best_start;
    if (!outcome) return false;
    if (!std::isfinite(best->energy_margin) || !std::isfinite(best->duration_s)) return false;
    // The figures' place in the plan order against the best plan's: true when not better.
    auto not_better = [&](double margin, double duration_s) {
      if (margin != best->energy_margin) return margin < best->energy_margin;
      return duration_s >= best->duration_s;
    };
    double flight_m = 0, speed_mps = 0;
    Position at = node.state.position;
    for (const auto& a : outcome->actions) {
      if (a.kind != ActionKind::go_to && a.kind != ActionKind::climb_to) continue;
      flight_m += std::hypot(a.target.east_m - at.east_m, a.target.north_m - at.north_m);
      speed_mps = std::max(speed_mps, effective_speed_mps(ctx_, node.caps, a.speed_mps));
      at = a.target;
    }
    // Slack for rounding: the bound may only ever be looser than the truth.
    const double margin_max = node.battery.soc_pessimistic -
                              problem_.energy.min_soc_for_distance(flight_m, speed_mps) -
                              problem_.limits.soc_landing_reserve + 1e-9;
    const double elapsed_s = node.state.t_s - problem_.state.t_s;
    const double duration_min_s =
        elapsed_s + flight_m / speed_mps - 1e-9 * (std::abs(node.state.t_s) + 1) - 1e-6;
    if (flight_m > 0 && speed_mps > 0 && std::isfinite(margin_max) &&
        std::isfinite(duration_min_s) && not_better(margin_max, duration_min_s))
      return true;
    if (!exact) exact = pessimistic_end(ctx_, node, *outcome, climb_out, &tape_);
    if (!*exact) return false;
    // The figures `finish` gives the plan.
    const double margin = (*exact)->soc_pessimistic - problem_.limits.soc_landing_reserve;
    const double duration_s = (*exact)->t_s - problem_.state.t_s;
    return std::isfinite(margin) && std::isfinite(duration_s) && not_better(margin, duration_s);
  }

  static int node_diagnoses(const Node& node) {
    int n = 0;
    for (const auto& [id, count] : node.state.procedures_flown) n += static_cast<int>(count);
    return n;
  }

  // Requirements flowing backwards: after this step the aircraft must still be able to end
  // the flight — reach the final waypoint or a landing site — on what its battery holds.
  std::optional<Rejection> backward_check(const Node& node) const {
    const auto& wps = problem_.mission.waypoints;
    if (node.next >= wps.size()) return std::nullopt;  // `done` checks the landing reserve
    const Position& p = node.state.position;
    double d =
        std::hypot(wps.back().position.east_m - p.east_m, wps.back().position.north_m - p.north_m);
    for (const auto& s : sites_)
      if (s.usable)
        d = std::min(d, std::hypot(s.position.east_m - p.east_m, s.position.north_m - p.north_m));
    const double v = effective_speed_mps(ctx_, node.caps, problem_.limits.max_speed_mps);
    const double need =
        problem_.energy.min_soc_for_distance(d, v) + problem_.limits.soc_landing_reserve;
    if (node.battery.soc_pessimistic < need)
      return Rejection{"energy_to_land",
                       fmt::format("pessimistic state of charge {:.3f}, ending the flight from "
                                   "here needs at least {:.3f}",
                                   node.battery.soc_pessimistic, need),
                       p, node.state.t_s};
    return std::nullopt;
  }

  void expand(const Node& node, std::size_t parent_id) {
    if (static_cast<std::size_t>(node.depth) >= max_depth_) return;
    ClimbOutMemo climb_out;  // one per node: its candidates share the climb out
    for (const auto& s : schemas_.schemas()) {
      if (stop_) return;
      if (s->root_only() && !node.root) continue;
      if (node.caps.forced_mode && s->plans_flight()) {
        const std::size_t m = *node.caps.forced_mode;
        const std::size_t id = record(parent_id, node.depth + 1, s->name(), {});
        set_verdict(
            id, Verdict::not_applicable,
            Rejection{"forced_mode",
                      fmt::format("a fault's impact forces mode {}: no further flight "
                                  "can be planned",
                                  m < problem_.model.modes.size() ? problem_.model.modes[m] : "?"),
                      node.state.position, node.state.t_s});
        continue;
      }
      if (const auto p = s->prospect(); p && hopeless(node, p->terminal, p->severity, nullptr))
        continue;
      try_schema(*s, node, parent_id, climb_out);
    }
  }

  void try_schema(const Schema& schema, const Node& node, std::size_t parent_id,
                  ClimbOutMemo& climb_out) {
    schema.expand(ctx_, node, [&](Candidate&& c) -> bool {
      if (stop_) return true;
      if (out_of_budget()) {
        timed_out_ = true;
        stop_ = true;
        return true;
      }
      if (!fallback_) ++evaluated_;  // the fallback's few candidates are outside the budget
      const std::size_t id = record(parent_id, node.depth + 1, schema.name(), c.args);
      if (c.not_applicable) {
        set_verdict(id, Verdict::not_applicable, c.not_applicable);
        return false;
      }
      if (options_.mode == SearchMode::best && !fallback_ && cannot_beat(node, c.outcome)) {
        set_verdict(id, Verdict::pruned,
                    Rejection{"bound", "cannot beat the best plan so far", node.state.position,
                              node.state.t_s});
        return false;
      }
      tape_.clear();  // what `hopeless` flew of this candidate, for its full prediction
      if (c.outcome.terminal &&
          hopeless(node, *c.outcome.terminal, c.outcome.severity, &c.outcome, &climb_out))
        return false;
      auto pred = predict_forward(ctx_, node, c.outcome, schema.name(), &climb_out,
                                  tape_.empty() ? nullptr : &tape_);
      if (c.outcome.terminal || !c.outcome.site.empty())
        if (auto* n = node_of(id)) n->route = pred ? pred->polyline : std::vector<Position>{};
      if (!pred) {
        if (auto* n = node_of(id)) {
          if (n->route.empty()) {
            n->route.push_back(node.state.position);
            for (const auto& a : c.outcome.actions)
              if (a.kind == ActionKind::go_to) n->route.push_back(a.target);
          }
        }
        set_verdict(id, Verdict::rejected, pred.error());
        return false;
      }
      const std::size_t mark = path_steps_.size();
      for (auto& st : pred->steps) path_steps_.push_back(std::move(st));
      path_schemas_.push_back(std::string(schema.name()));
      path_nodes_.push_back(id);
      if (c.outcome.terminal) {
        finish(*pred, c.outcome, id);
      } else {
        Node& next = pred->node;
        next.caps = get_ac_capabilities(problem_.model, next.state, next.health);
        if (auto r = backward_check(next)) {
          set_verdict(id, Verdict::rejected, r);
        } else {
          set_verdict(id, Verdict::accepted);
          expand(next, id);
        }
      }
      path_steps_.resize(mark);
      path_schemas_.pop_back();
      path_nodes_.pop_back();
      return stop_;
    });
  }

  void finish(const Prediction& pred, const Outcome& outcome, std::size_t id) {
    Plan p;
    p.terminal = *outcome.terminal;
    p.severity = pred.node.severity;
    p.goals_lost = pred.node.goals_lost;
    p.diagnoses = node_diagnoses(pred.node) - root_diagnoses_;
    p.energy_margin = pred.node.battery.soc_pessimistic - problem_.limits.soc_landing_reserve;
    p.duration_s = pred.node.state.t_s - problem_.state.t_s;
    p.start = problem_.state.position;
    p.start_t_s = problem_.state.t_s;
    p.start_soc = root_->battery.soc_nominal;
    p.start_soc_pessimistic = root_->battery.soc_pessimistic;
    p.start_ground_speed_mps = problem_.state.ground_speed_mps;
    // Untraced best mode keeps a plan better than every incumbent so far unchecked while nothing
    // depends on it (`settle`); only with finite figures, where the plan order is transitive.
    const bool lazy = lazy_checks_ && !fallback_ && p.terminal != Terminal::parachute &&
                      finite_figures(p) && (!best_ || finite_figures(*best_));
    if (!pending_.empty() && (!lazy || !better(p, pending_.back().plan))) settle();
    if (options_.mode == SearchMode::best && pending_.empty() && best_ && !better(p, *best_)) {
      set_verdict(id, Verdict::accepted);
      return;
    }
    // The names and steps only for a plan that is kept (the order above reads its figures alone).
    p.site = outcome.site;
    p.route = outcome.route;
    p.steps = path_steps_;
    p.schemas = path_schemas_;
    if (lazy) {
      // Bounded: after a run of improvements the newest ones are checked, so the search holds
      // the active path and a few plans, never one plan per improvement.
      if (pending_.size() >= kMaxUncheckedIncumbents) settle();
      set_verdict(id, Verdict::accepted);
      pending_.push_back({std::move(p), path_nodes_, id});
      return;
    }
    if (options_.checker && p.terminal != Terminal::parachute) {
      auto violations = options_.checker(p);
      if (!violations.empty()) {
        ++validator_rejections_;
        Rejection r = violations.front();
        r.check = "validator:" + r.check;
        set_verdict(id, Verdict::rejected, r);
        return;
      }
    }
    p.validated = options_.checker || p.terminal == Terminal::parachute ? true : false;
    set_verdict(id, Verdict::accepted);
    best_ = std::move(p);
    best_nodes_ = path_nodes_;
    if (options_.mode == SearchMode::first || fallback_) stop_ = true;
  }

  static bool finite_figures(const Plan& p) {
    return std::isfinite(p.energy_margin) && std::isfinite(p.duration_s);
  }

  // Validates the unchecked incumbents, newest first, until one passes: it becomes the best
  // plan (each was better than the one before, so the eager search would have ended with the
  // newest that passes, or with the best plan before them all).
  void settle() {
    while (!pending_.empty()) {
      Pending c = std::move(pending_.back());
      pending_.pop_back();
      auto violations = options_.checker(c.plan);
      if (!violations.empty()) {
        ++validator_rejections_;
        Rejection r = violations.front();
        r.check = "validator:" + r.check;
        set_verdict(c.id, Verdict::rejected, r);
        continue;
      }
      c.plan.validated = true;
      best_ = std::move(c.plan);
      best_nodes_ = std::move(c.nodes);
      pending_.clear();
    }
  }

  void mark_chosen() {
    for (std::size_t id : best_nodes_) set_verdict(id, Verdict::chosen);
  }

  const Problem& problem_;
  const Options& options_;
  const SchemaSet& schemas_;
  Context ctx_;
  std::size_t max_depth_ = 0;
  std::vector<LandingSiteInfo> sites_;
  Trace trace_;
  std::size_t next_id_ = 1;
  std::vector<Step> path_steps_;
  std::vector<std::string> path_schemas_;
  std::vector<std::size_t> path_nodes_;
  std::optional<Plan> best_;
  struct Pending {
    Plan plan;
    std::vector<std::size_t> nodes;
    std::size_t id = 0;
  };
  static constexpr std::size_t kMaxUncheckedIncumbents = 8;
  std::vector<Pending> pending_;  // unchecked incumbents, each better than the one before
  std::vector<std::size_t> best_nodes_;
  PessimisticTape tape_;  // the pessimistic halves of the candidate being tried, when flown
  std::optional<Node> root_;
  std::size_t evaluated_ = 0;
  std::size_t validator_rejections_ = 0;
  int root_diagnoses_ = 0;
  bool skip_hopeless_ = false;
  bool lazy_checks_ = false;
  bool stop_ = false;
  bool timed_out_ = false;
  bool fallback_ = false;
};

}  // namespace

Node root_node(const Problem& problem) {
  Node n;
  n.state = problem.state;
  if (!std::isfinite(n.state.soc_fraction)) n.state.soc_fraction = 0;
  n.state.soc_fraction = std::clamp(n.state.soc_fraction, 0.0, 1.0);
  const double sigma = std::isfinite(n.state.soc_sigma) ? std::max(0.0, n.state.soc_sigma) : 0.0;
  n.battery = {n.state.soc_fraction, std::max(0.0, n.state.soc_fraction - 2 * sigma)};
  n.health = problem.health;
  n.caps = get_ac_capabilities(problem.model, n.state, n.health);
  n.root = true;
  n.exempt_volumes = problem.airspace.foreign_volumes_at(n.state.position, n.state.t_s);
  return n;
}

Decision decide(const Problem& problem, const Options& options, const SchemaSet& schemas) {
  Search search(problem, options, schemas);
  return search.run();
}

Decision decide(const Problem& problem, const Options& options) {
  static const SchemaSet kTable1 = table1_schemas();
  return decide(problem, options, kTable1);
}

}  // namespace haven::planning
