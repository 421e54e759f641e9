#pragma once
// C' = get_ac_capabilities(X, F, C) (paper, Algorithm 1 line 3; decision.md "Capabilities").
//
// Faults assumed present: every BAD fault, and — the worst case over an ambiguity group — every
// member of every group and every SUSPECT fault (only one member is faulty, but the plan must be
// safe whichever it is; the worst case over members is the union of their losses and the
// intersection of their restrictions). UNKNOWN counts as good: at start-up every fault is
// unknown and the aircraft must still be able to fly.
//
// Functions: what each present fault takes away alone (the compiled fault_functions) and what
// the impacts in force list as lost, then the AND/OR tree upwards: an `all` gate is lost with
// any child, an `any` gate only with all of them (so two faults can take what neither takes
// alone). An impact of one fault is in force when the fault is assumed present; an impact of
// several faults (an ambiguity group's) while such a group is ambiguous. Applied recoveries
// restore their functions and lift the impacts whose faults they trigger on. Restrictions:
// impacts' ∩ recoveries' (the aircraft's own limits are applied by the checks).
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haven/core/bitset.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/planning/types.hpp"

namespace haven::planning {

struct Capabilities {
  core::Bitset functions;                      // available, per model function index
  std::map<std::string, fml::Range> restrict;  // variable id → allowed range (intersected)
  std::size_t mode = 0;                        // index into the model's modes
  // Set when an impact in force forces a mode (e.g. GPS lost → land): the autopilot takes over
  // in that mode, so the search expands no schema that plans flight (Schema::plans_flight: FP,
  // AD, S, DA); R (a recovery may lift the impact), LI and P still apply. A recovery's result
  // mode clears it.
  std::optional<std::size_t> forced_mode;
  core::Bitset assumed_faults;          // faults the plan must survive
  bool infeasible_restriction = false;  // some range became empty (min > max)

  bool has(std::size_t function) const;
  // Convenience bounds (±inf when unrestricted).
  double min_of(std::string_view var) const;
  double max_of(std::string_view var) const;
  friend bool operator==(const Capabilities&, const Capabilities&) = default;
};

// `present` = faults assumed present; `applied` = indices of recoveries in force.
Capabilities capabilities_for(const fml::CompiledModel& model, const core::Bitset& present,
                              const std::vector<std::size_t>& applied, std::size_t mode,
                              const std::vector<AmbiguityGroup>& groups = {});

// The faults the plan must survive under `health` (see above).
core::Bitset assumed_faults(const fml::CompiledModel& model, const Health& health);

// Recovery indices named in state.recoveries_used (unknown names are ignored).
std::vector<std::size_t> applied_recoveries(const fml::CompiledModel& model, const State& state);

Capabilities get_ac_capabilities(const fml::CompiledModel& model, const State& state,
                                 const Health& health);

// What each member of a group would leave the aircraft with: the member evaluated alone on top of
// the BAD faults, in the group's order (members outside the model skipped). Its capabilities'
// assumed_faults are empty: the outcomes compare by effects, not causes.
struct MemberOutcome {
  std::size_t fault = 0;
  Capabilities caps;
};
std::vector<MemberOutcome> member_outcomes(const fml::CompiledModel& model, const Health& health,
                                           const AmbiguityGroup& group, const State& state);

// Whether the members of a group leave the aircraft with different capabilities (then active
// diagnosis is worth flying).
bool impacts_differ(const AmbiguityGroup& group, const std::vector<MemberOutcome>& outcomes);

// The member whose capabilities are worst (most functions lost, then tightest altitude floor,
// then lowest index): the outcome an AD step is planned for.
std::size_t worst_member(const AmbiguityGroup& group, const std::vector<MemberOutcome>& outcomes);

// The health after the procedure resolved `group` to `member`: member BAD, the others GOOD,
// the group removed.
Health resolve(const Health& health, std::size_t group_index, std::size_t member);

}  // namespace haven::planning
