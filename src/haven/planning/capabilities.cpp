#include "haven/planning/capabilities.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace haven::planning {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void intersect(std::map<std::string, fml::Range>& into,
               const std::map<std::string, fml::Range>& r) {
  for (const auto& [var, range] : r) {
    auto& cur = into[var];
    if (range.min) cur.min = cur.min ? std::max(*cur.min, *range.min) : *range.min;
    if (range.max) cur.max = cur.max ? std::min(*cur.max, *range.max) : *range.max;
  }
}

// A restriction by its variable. The map holds a handful of variables; a scan by string_view
// costs no allocation, where find(std::string) made one for every name past the short-string
// buffer ("ground_speed_mps") on every leg the planner flies.
const fml::Range* range_of(const Capabilities& caps, std::string_view var) {
  for (const auto& [id, range] : caps.restrict)
    if (id == var) return &range;
  return nullptr;
}

}  // namespace

bool Capabilities::has(std::size_t function) const {
  return function < functions.size() && functions.test(function);
}

double Capabilities::min_of(std::string_view var) const {
  const fml::Range* r = range_of(*this, var);
  return r && r->min ? *r->min : -kInf;
}

double Capabilities::max_of(std::string_view var) const {
  const fml::Range* r = range_of(*this, var);
  return r && r->max ? *r->max : kInf;
}

Capabilities capabilities_for(const fml::CompiledModel& model, const core::Bitset& present,
                              const std::vector<std::size_t>& applied, std::size_t mode,
                              const std::vector<AmbiguityGroup>& groups) {
  Capabilities caps;
  caps.mode = mode;
  caps.assumed_faults = present;
  const std::size_t n = model.functions.size();
  // Per function, in one buffer: lost directly, restored by a recovery, and the state of the
  // memoised evaluation below.
  enum : std::uint8_t { kLost = 1, kRestored = 2, kVisiting = 4, kDone = 8, kAvailable = 16 };
  std::vector<std::uint8_t> fn_state(n, 0);
  for (std::size_t f = 0; f < model.fault_functions.size() && f < present.size(); ++f) {
    if (!present.test(f)) continue;
    for (std::size_t fn : model.fault_functions[f].lost)
      if (fn < n) fn_state[fn] |= kLost;
  }
  // Faults handled by an applied recovery no longer count against functions or impacts (with
  // none applied, no fault is: an empty set, as a set of no faults).
  core::Bitset mitigated(applied.empty() ? 0 : present.size());
  for (std::size_t r : applied) {
    if (r >= model.recoveries.size()) continue;
    for (std::size_t f : model.recoveries[r].trigger)
      if (f < mitigated.size()) mitigated.set(f);
    for (std::size_t fn : model.recoveries[r].restores)
      if (fn < n) fn_state[fn] |= kRestored;
  }
  for (const auto& impact : model.impacts) {
    bool applies = false;
    bool all_mitigated = !impact.faults.empty();
    for (std::size_t f : impact.faults)
      if (f >= mitigated.size() || !mitigated.test(f)) all_mitigated = false;
    if (impact.faults.size() == 1) {
      const std::size_t f = impact.faults.front();
      applies = f < present.size() && present.test(f);
    } else {
      // The impact of an ambiguity group: in force while such a group (or a part of it with
      // two or more members) is still ambiguous.
      for (const auto& g : groups) {
        if (g.faults.size() < 2) continue;
        bool inside = true;
        for (std::size_t f : g.faults)
          if (std::find(impact.faults.begin(), impact.faults.end(), f) == impact.faults.end())
            inside = false;
        if (inside) applies = true;
      }
    }
    if (!applies || all_mitigated) continue;
    for (std::size_t fn : impact.lost)
      if (fn < n) fn_state[fn] |= kLost;
    intersect(caps.restrict, impact.restrict);
    if (impact.force_mode) {
      caps.mode = *impact.force_mode;
      caps.forced_mode = *impact.force_mode;
    }
  }
  for (std::size_t r : applied) {
    if (r >= model.recoveries.size()) continue;
    intersect(caps.restrict, model.recoveries[r].restrict);
    if (model.recoveries[r].result_mode) {
      caps.mode = *model.recoveries[r].result_mode;
      caps.forced_mode.reset();
    }
  }

  // Evaluate the AND/OR tree bottom-up by memoised recursion (the tree is acyclic; a guard
  // against malformed input treats a revisited node as lost).
  auto eval = [&](auto&& self, std::size_t i) -> bool {
    if (fn_state[i] & kDone) return (fn_state[i] & kAvailable) != 0;
    if (fn_state[i] & kVisiting) return false;
    fn_state[i] |= kVisiting;
    const auto& fn = model.functions[i];
    bool ok = !(fn_state[i] & kLost);
    if (!fn.children.empty()) {
      bool gate = fn.gate == fml::Gate::all;
      for (std::size_t ch : fn.children) {
        if (ch >= n) continue;
        bool a = self(self, ch);
        gate = fn.gate == fml::Gate::all ? (gate && a) : (gate || a);
      }
      ok = ok && gate;
    }
    if (fn_state[i] & kRestored) ok = true;
    fn_state[i] =
        static_cast<std::uint8_t>((fn_state[i] & ~kVisiting) | kDone | (ok ? kAvailable : 0));
    return ok;
  };
  caps.functions = core::Bitset(n);
  for (std::size_t i = 0; i < n; ++i)
    if (eval(eval, i)) caps.functions.set(i);
  for (const auto& [var, range] : caps.restrict)
    if (range.min && range.max && *range.min > *range.max) caps.infeasible_restriction = true;
  return caps;
}

core::Bitset assumed_faults(const fml::CompiledModel& model, const Health& health) {
  core::Bitset present(model.faults.size());
  for (std::size_t f = 0; f < health.labels.size() && f < present.size(); ++f)
    if (health.labels[f] == FaultLabel::bad || health.labels[f] == FaultLabel::suspect)
      present.set(f);
  for (const auto& g : health.groups)
    for (std::size_t f : g.faults)
      if (f < present.size()) present.set(f);
  return present;
}

std::vector<std::size_t> applied_recoveries(const fml::CompiledModel& model, const State& state) {
  std::vector<std::size_t> out;
  for (std::size_t r = 0; r < model.recoveries.size(); ++r)
    if (std::find(state.recoveries_used.begin(), state.recoveries_used.end(),
                  model.recoveries[r].id) != state.recoveries_used.end())
      out.push_back(r);
  return out;
}

namespace {
std::size_t mode_of(const fml::CompiledModel& model, const State& state) {
  std::size_t m = state.mode.empty() ? 0 : model.mode_index(state.mode);
  return m == fml::kNone ? 0 : m;
}

core::Bitset bad_only(const fml::CompiledModel& model, const Health& health) {
  core::Bitset present(model.faults.size());
  for (std::size_t f = 0; f < health.labels.size() && f < present.size(); ++f)
    if (health.labels[f] == FaultLabel::bad) present.set(f);
  return present;
}

// Smaller is worse: (functions available, −altitude floor, −index) compared lexicographically.
struct MemberScore {
  std::size_t available;
  double floor_m;
};
}  // namespace

Capabilities get_ac_capabilities(const fml::CompiledModel& model, const State& state,
                                 const Health& health) {
  return capabilities_for(model, assumed_faults(model, health), applied_recoveries(model, state),
                          mode_of(model, state), health.groups);
}

std::vector<MemberOutcome> member_outcomes(const fml::CompiledModel& model, const Health& health,
                                           const AmbiguityGroup& group, const State& state) {
  const auto applied = applied_recoveries(model, state);
  const auto base = bad_only(model, health);
  const std::size_t mode = mode_of(model, state);
  std::vector<MemberOutcome> out;
  out.reserve(group.faults.size());
  for (std::size_t f : group.faults) {
    if (f >= base.size()) continue;
    auto present = base;
    present.set(f);
    out.push_back({f, capabilities_for(model, present, applied, mode)});
    out.back().caps.assumed_faults = core::Bitset();
  }
  return out;
}

bool impacts_differ(const AmbiguityGroup& group, const std::vector<MemberOutcome>& outcomes) {
  if (group.faults.size() < 2) return false;
  for (const auto& o : outcomes)
    if (!(o.caps == outcomes.front().caps)) return true;
  return false;
}

std::size_t worst_member(const AmbiguityGroup& group, const std::vector<MemberOutcome>& outcomes) {
  std::size_t worst = group.faults.empty() ? fml::kNone : group.faults.front();
  std::optional<MemberScore> worst_score;
  for (const auto& o : outcomes) {
    MemberScore s{o.caps.functions.count(), o.caps.min_of("alt_agl_m")};
    if (!worst_score || s.available < worst_score->available ||
        (s.available == worst_score->available && s.floor_m > worst_score->floor_m)) {
      worst_score = s;
      worst = o.fault;
    }
  }
  return worst;
}

Health resolve(const Health& health, std::size_t group_index, std::size_t member) {
  Health out = health;
  if (group_index >= out.groups.size()) return out;
  for (std::size_t f : out.groups[group_index].faults) {
    if (f >= out.labels.size()) out.labels.resize(f + 1, FaultLabel::good);
    out.labels[f] = f == member ? FaultLabel::bad : FaultLabel::good;
  }
  out.groups.erase(out.groups.begin() + static_cast<std::ptrdiff_t>(group_index));
  return out;
}

}  // namespace haven::planning
