#pragma once
// The compiled FML model: the one artifact the on-board parts (monitor, diagnosis, planning)
// load. Immutable after compilation (house rule 3). Everything is addressed by index; ids are
// kept for output. Fault and test ids are dotted paths ("autopilot.lidar.stuck").
//
// Contract with the diagnosis: for every mode m and every test t,
//   matrices[m].cover[t] is the set of faults f with D_m[t][f] = 1 (a Bitset of faults.size()),
//   matrices[m].observable[t] says whether t exists in mode m at all.
// Tests with `active = true` are observable only while a procedure that enables them runs.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "haven/core/bitset.hpp"

namespace haven::fml {

inline constexpr int kCompiledSchemaVersion = 1;
inline constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// A closed range on an operational variable; an absent bound is unbounded.
struct Range {
  std::optional<double> min;
  std::optional<double> max;
  friend bool operator==(const Range&, const Range&) = default;
};

struct Variable {
  std::string id;    // e.g. "alt_agl_m"
  std::string unit;  // e.g. "m"
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

struct ComponentInfo {
  std::string id;              // dotted path
  std::size_t parent = kNone;  // index into components, kNone at top level
};

struct FaultInfo {
  std::string id;                 // dotted path: component path + "." + local id
  std::size_t component = kNone;  // index into components
  std::optional<double> prior;    // probability, when the model gives one
};

struct TestInfo {
  std::string id;  // dotted path
  std::size_t component = kNone;
  bool active = false;    // an active-diagnosis ("AD") test
  bool latching = false;  // a FAIL stays until cleared
};

enum class Gate { all, any };

struct FunctionInfo {
  std::string id;
  Gate gate = Gate::all;
  std::vector<std::size_t> children;        // indices into functions
  std::vector<std::size_t> implemented_by;  // indices into components (leaves)
  std::size_t parent = kNone;
};

// Earliest and latest seconds after fault onset at which a test can first fire.
struct AlarmWindow {
  std::size_t test = kNone;
  std::size_t fault = kNone;
  double earliest_s = 0;
  double latest_s = 0;
};

struct ModeMatrix {
  std::string mode;
  std::vector<bool> observable;      // per test
  std::vector<core::Bitset> cover;   // per test: faults it detects in this mode
  std::vector<AlarmWindow> windows;  // one per (test, fault) with cover bit set
};

struct Requirements {
  std::vector<std::size_t> modes;              // indices into modes; empty = any mode
  std::map<std::string, Range> variables;      // e.g. alt_agl_m ≥ 2, ground_speed_mps ≤ 1
  std::optional<std::string> at_waypoint_tag;  // e.g. "ad_allowed"
};

// The maneuver an active-diagnosis procedure flies; the executive knows how to fly each.
struct Maneuver {
  double climb_m = 0;  // climb by this much, then come back
  double hold_s = 0;   // hold at the top
};

struct Procedure {
  std::string id;
  Maneuver maneuver;
  double duration_s = 0;
  std::vector<std::size_t> enables;  // indices into tests (all active tests)
  Requirements conditions;           // FML key `requires`
  double cost = 1;
  std::uint32_t max_uses = 0;  // 0 = unlimited
};

struct Refinement {
  std::vector<std::size_t> group;  // indices into faults
  std::vector<Procedure> procedures;
};

struct Impact {
  std::vector<std::size_t> faults;  // the ambiguity group (indices into faults)
  std::vector<std::size_t> lost;    // indices into functions
  std::vector<std::size_t> degraded;
  std::map<std::string, Range> restrict;  // variable id → allowed range
  std::optional<std::size_t> force_mode;
};

struct Recovery {
  std::string id;
  std::vector<std::size_t> trigger;  // faults
  Requirements conditions;           // FML key `requires`
  std::optional<std::size_t> result_mode;
  std::vector<std::size_t> restores;  // functions
  std::map<std::string, Range> restrict;
  bool once = false;
};

// What each fault alone takes away (effects reached + the AND/OR tree over implementing
// components), before the explicit `impacts` restrictions.
struct FaultFunctions {
  std::vector<std::size_t> lost;  // indices into functions
  std::vector<std::size_t> degraded;
};

struct CompiledModel {
  int schema_version = kCompiledSchemaVersion;
  std::string system;
  std::vector<std::string> modes;  // modes[0] is the initial mode
  std::vector<Variable> variables;
  std::vector<ComponentInfo> components;
  std::vector<FaultInfo> faults;
  std::vector<TestInfo> tests;
  std::vector<FunctionInfo> functions;
  std::vector<ModeMatrix> matrices;             // one per mode, same order as modes
  std::vector<FaultFunctions> fault_functions;  // per fault
  std::vector<Impact> impacts;
  std::vector<Refinement> refinements;
  std::vector<Recovery> recoveries;

  std::size_t mode_index(const std::string& mode) const;
  std::size_t fault_index(const std::string& id) const;
  std::size_t test_index(const std::string& id) const;
  std::size_t function_index(const std::string& id) const;
};

}  // namespace haven::fml
