#pragma once
// The FML source model: what a `.fml.yaml` file (and the files it includes) says, element by
// element, each with the place it was written. The loader (parse.hpp) fills it, the validator
// and compiler (compile.hpp) read it. Names are kept as written (local ids, relative or dotted
// references); resolution to dotted paths happens in the compiler. Spec: docs/formats/fml.md.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "haven/core/diagnostic.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::fml {

// A name or reference as written, with where it was written.
struct Name {
  std::string text;
  core::SourceLocation where;
};

// A propagation delay window in seconds, min ≤ max; max may be +infinity (".inf": no bound).
struct DelayWindow {
  double min_s = 0;
  double max_s = 0;
};

// One cause → effect edge as written: a plain reference, or a map with its own delay and modes.
struct CauseDecl {
  Name ref;
  std::optional<DelayWindow> delay_s;      // overrides the node's default
  std::optional<std::vector<Name>> modes;  // overrides the node's default
};

struct FaultDecl {
  Name id;
  std::optional<double> prior;
  // A partial failure mode leaves its component working: it takes away only what its effects
  // and impacts say, not every function the component implements (e.g. a GPS altitude bias).
  bool partial = false;
  std::string description;
};

enum class NodeKind { anomaly, test, effect, output };
enum class EffectKind { lost, degraded };

// An anomaly, test, effect or output-port rule: active when any / all of its causes are.
struct NodeDecl {
  NodeKind kind = NodeKind::anomaly;
  Name id;  // for an output rule: the port
  Gate gate = Gate::any;
  std::vector<CauseDecl> causes;
  std::optional<DelayWindow> delay_s;      // default for every cause edge
  std::optional<std::vector<Name>> modes;  // default for every cause edge; for a test, also
                                           // the modes in which it is observable
  bool active = false;                     // test: observable only during a procedure
  bool latching = false;                   // test: a FAIL stays until cleared
  Name function;                           // effect: the function it takes away
  EffectKind impact = EffectKind::lost;    // effect
  std::string description;
  core::SourceLocation where;
};

struct ConnectionDecl {
  Name from;
  Name to;
  std::optional<DelayWindow> delay_s;
  std::optional<std::vector<Name>> modes;
  core::SourceLocation where;
};

struct ComponentDecl {
  Name id;
  std::string description;
  std::vector<Name> in_ports;
  std::vector<Name> out_ports;
  std::vector<FaultDecl> faults;
  std::vector<NodeDecl> nodes;  // anomalies, tests, effects, outputs in file order
  std::vector<ComponentDecl> components;
  std::vector<ConnectionDecl> connections;
};

struct FunctionDecl {
  Name id;
  Gate gate = Gate::all;
  bool gate_given = false;
  std::vector<Name> children;
  std::vector<Name> implemented_by;
  std::string description;
};

struct RangeDecl {
  std::optional<double> min;
  std::optional<double> max;
  core::SourceLocation where;
};

using Restrictions = std::vector<std::pair<Name, RangeDecl>>;

struct RequirementsDecl {
  std::vector<Name> modes;
  Restrictions variables;
  std::optional<Name> at_waypoint_tag;
};

struct VariableDecl {
  Name id;
  std::string unit;
  std::optional<double> min;
  std::optional<double> max;
  std::string description;
};

struct ImpactDecl {
  std::vector<Name> faults;
  std::vector<Name> lost;
  std::vector<Name> degraded;
  Restrictions restrict;
  std::optional<Name> force_mode;
  std::string description;
  core::SourceLocation where;
};

struct ProcedureDecl {
  Name id;
  Maneuver maneuver;
  double duration_s = 0;
  std::vector<Name> enables;
  RequirementsDecl conditions;  // FML key `requires`
  double cost = 1;
  std::uint32_t max_uses = 0;
  std::string description;
};

struct RefinementDecl {
  std::vector<Name> group;
  std::vector<ProcedureDecl> procedures;
  core::SourceLocation where;
};

struct RecoveryDecl {
  Name id;
  std::vector<Name> trigger;
  RequirementsDecl conditions;  // FML key `requires`
  std::optional<Name> result_mode;
  std::vector<Name> restores;
  Restrictions restrict;
  bool once = false;
  std::string description;
};

struct ModelDecl {
  int fml_version = 1;
  Name system;
  std::vector<Name> modes;
  std::vector<VariableDecl> variables;
  std::vector<ComponentDecl> components;
  std::vector<ConnectionDecl> connections;  // between top-level components
  std::vector<FunctionDecl> functions;
  std::vector<ImpactDecl> impacts;
  std::vector<RefinementDecl> refinements;
  std::vector<RecoveryDecl> recoveries;
  std::vector<std::string> files;  // the root file first, then every included file
};

}  // namespace haven::fml
