// Name resolution, validation and compilation of an FML model (see compile.hpp).
#include "haven/fml/compile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"

namespace haven::fml {

namespace {

const char* kind_name(GraphNodeKind k) {
  switch (k) {
    case GraphNodeKind::fault: return "a fault";
    case GraphNodeKind::anomaly: return "an anomaly";
    case GraphNodeKind::test: return "a test";
    case GraphNodeKind::effect: return "an effect";
    case GraphNodeKind::in_port: return "an input port";
    case GraphNodeKind::out_port: return "an output port";
  }
  return "a node";
}

std::string join_path(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

std::string fmt_number(double x) { return fmt::format("{}", x); }

class Compiler {
 public:
  Compiler(const ModelDecl& decl, core::Diagnostics& diagnostics)
      : decl_(decl), diag_(diagnostics) {}

  core::Result<Compilation> run() {
    declare_modes();
    declare_variables();
    for (const auto& c : decl_.components) declare_component(c, "", kNone);
    graph_.mode_count = model_.modes.size();
    declare_functions();
    for (std::size_t i = 0; i < decl_.components.size(); ++i)
      resolve_component(decl_.components[i], "", kNone);
    resolve_connections(decl_.connections, "", kNone);
    resolve_function_tree();
    resolve_effects();
    resolve_impacts();
    resolve_refinements();
    resolve_recoveries();
    if (diag_.has_errors() || model_.modes.empty()) {
      return core::fail(
          core::ErrorKind::invalid,
          fmt::format("{}: invalid model: {} error(s)", file_name(), diag_.error_count()), diag_);
    }
    build_matrices();
    build_fault_functions();
    soundness_warnings();
    return Compilation{std::move(model_), std::move(graph_)};
  }

 private:
  std::string file_name() const {
    return decl_.files.empty() ? std::string("<input>") : decl_.files.front();
  }

  // ---- modes and variables -------------------------------------------------------------------
  void declare_modes() {
    model_.system = decl_.system.text;
    for (const auto& m : decl_.modes) {
      if (mode_index_.count(m.text)) {
        diag_.error(m.where, fmt::format("duplicate mode '{}'", m.text));
        continue;
      }
      mode_index_[m.text] = model_.modes.size();
      model_.modes.push_back(m.text);
    }
  }

  void declare_variables() {
    for (const auto& v : decl_.variables) {
      if (variable_index_.count(v.id.text)) {
        diag_.error(v.id.where, fmt::format("duplicate variable '{}'", v.id.text));
        continue;
      }
      variable_index_[v.id.text] = model_.variables.size();
      Variable var;
      var.id = v.id.text;
      var.unit = v.unit;
      if (v.min) var.min = *v.min;
      if (v.max) var.max = *v.max;
      model_.variables.push_back(std::move(var));
      variable_names_.push_back(v.id.text);
    }
  }

  std::optional<std::size_t> mode(const Name& n, const std::string& what) {
    auto it = mode_index_.find(n.text);
    if (it == mode_index_.end()) {
      diag_.error(n.where, fmt::format("{}: undeclared mode '{}'", what, n.text),
                  core::did_you_mean(n.text, model_.modes));
      return std::nullopt;
    }
    return it->second;
  }

  std::vector<bool> mode_mask(const std::optional<std::vector<Name>>& modes,
                              const std::string& what) {
    if (!modes) return {};
    std::vector<bool> mask(model_.modes.size(), false);
    for (const auto& m : *modes)
      if (auto i = mode(m, what)) mask[*i] = true;
    return mask;
  }

  // ---- components and their nodes -------------------------------------------------------------
  struct Scope {
    std::string path;
    std::map<std::string, std::string> names;  // local name → kind, for duplicate checks
  };

  bool claim(Scope& scope, const Name& name, const std::string& kind) {
    auto [it, inserted] = scope.names.emplace(name.text, kind);
    if (!inserted) {
      diag_.error(name.where,
                  fmt::format("duplicate name '{}' in {}: already used by {}", name.text,
                              scope.path.empty() ? std::string("the model")
                                                 : fmt::format("component '{}'", scope.path),
                              it->second));
    }
    return inserted;
  }

  std::size_t add_node(std::string id, GraphNodeKind kind, Gate gate, std::size_t component,
                       std::size_t item, core::SourceLocation where) {
    const std::size_t index = graph_.nodes.size();
    node_index_[id] = index;
    node_names_.push_back(id);
    graph_.nodes.push_back({std::move(id), kind, gate, component, item, std::move(where)});
    return index;
  }

  void declare_component(const ComponentDecl& c, const std::string& parent_path,
                         std::size_t parent) {
    const std::string path = join_path(parent_path, c.id.text);
    if (component_index_.count(path)) {
      // Nested duplicates were reported by the parent's scope.
      if (parent_path.empty())
        diag_.error(c.id.where, fmt::format("duplicate component '{}'", path));
      return;
    }
    declared_.insert(&c);
    const std::size_t ci = model_.components.size();
    component_index_[path] = ci;
    component_names_.push_back(path);
    model_.components.push_back({path, parent});
    Scope scope;
    scope.path = path;
    for (const auto& child : c.components) claim(scope, child.id, "a component");
    for (const auto& p : c.in_ports) {
      if (!claim(scope, p, "a port")) continue;
      add_node(join_path(path, p.text), GraphNodeKind::in_port, Gate::any, ci, kNone, p.where);
    }
    for (const auto& p : c.out_ports) {
      if (!claim(scope, p, "a port")) continue;
      add_node(join_path(path, p.text), GraphNodeKind::out_port, Gate::any, ci, kNone, p.where);
    }
    for (const auto& f : c.faults) {
      if (!claim(scope, f.id, "a fault")) continue;
      const std::size_t fi = model_.faults.size();
      std::string id = join_path(path, f.id.text);
      model_.faults.push_back({id, ci, f.prior});
      fault_partial_.push_back(f.partial);
      graph_.fault_nodes.push_back(
          add_node(std::move(id), GraphNodeKind::fault, Gate::any, ci, fi, f.id.where));
    }
    std::set<std::string> output_ports;
    for (const auto& n : c.nodes) {
      if (n.kind == NodeKind::output) {
        if (!output_ports.insert(n.id.text).second)
          diag_.error(n.id.where, fmt::format("component '{}': a second output rule for port '{}'",
                                              path, n.id.text));
        continue;
      }
      const char* kind = n.kind == NodeKind::anomaly ? "an anomaly"
                         : n.kind == NodeKind::test  ? "a test"
                                                     : "an effect";
      if (!claim(scope, n.id, kind)) continue;
      std::string id = join_path(path, n.id.text);
      if (n.kind == NodeKind::test) {
        const std::size_t ti = model_.tests.size();
        model_.tests.push_back({id, ci, n.active, n.latching});
        test_where_.push_back(n.id.where);
        graph_.test_nodes.push_back(
            add_node(std::move(id), GraphNodeKind::test, n.gate, ci, ti, n.id.where));
        std::vector<bool> observable =
            mode_mask(n.modes, fmt::format("test '{}'", path + "." + n.id.text));
        if (observable.empty()) observable.assign(model_.modes.size(), true);
        graph_.test_modes.push_back(std::move(observable));
      } else if (n.kind == NodeKind::anomaly) {
        add_node(std::move(id), GraphNodeKind::anomaly, n.gate, ci, kNone, n.id.where);
      } else {
        const std::size_t ei = graph_.effects.size();
        graph_.effects.push_back(
            {add_node(std::move(id), GraphNodeKind::effect, n.gate, ci, ei, n.id.where), kNone,
             n.impact});
      }
    }
    for (const auto& child : c.components) declare_component(child, path, ci);
  }

  // Resolves a cause reference written in component `path` to a node.
  std::optional<std::size_t> resolve_cause(const Name& ref, const std::string& path,
                                           const std::string& what) {
    const std::string& r = ref.text;
    if (r.starts_with("in.") || r.starts_with("out.")) {
      const bool in = r.starts_with("in.");
      const std::string port = r.substr(in ? 3 : 4);
      const std::string id = join_path(path, port);
      auto it = node_index_.find(id);
      const GraphNodeKind want = in ? GraphNodeKind::in_port : GraphNodeKind::out_port;
      if (it != node_index_.end() && graph_.nodes[it->second].kind == want) return it->second;
      std::vector<std::string> ports;
      for (const auto& [name, index] : node_index_)
        if (graph_.nodes[index].kind == want && name.starts_with(path + ".") &&
            name.find('.', path.size() + 1) == std::string::npos)
          ports.push_back(std::string(in ? "in." : "out.") + name.substr(path.size() + 1));
      diag_.error(ref.where,
                  fmt::format("{}: component '{}' has no {} port '{}'", what, path,
                              in ? "input" : "output", port),
                  core::did_you_mean(r, ports));
      return std::nullopt;
    }
    for (const std::string& candidate : {join_path(path, r), r}) {
      auto it = node_index_.find(candidate);
      if (it != node_index_.end()) {
        const GraphNode& node = graph_.nodes[it->second];
        if (node.kind == GraphNodeKind::effect) {
          diag_.error(ref.where, fmt::format("{}: '{}' is an effect; effects are terminal and "
                                             "cannot cause anything",
                                             what, candidate));
          return std::nullopt;
        }
        return it->second;
      }
      if (component_index_.count(candidate)) {
        diag_.error(ref.where, fmt::format("{}: '{}' is a component; expected a fault, anomaly, "
                                           "test or port",
                                           what, candidate));
        return std::nullopt;
      }
    }
    // Suggest among the names visible from here: local names and absolute paths.
    std::vector<std::string> known;
    const std::string prefix = path + ".";
    for (const auto& name : node_names_) {
      known.push_back(name);
      if (name.starts_with(prefix)) known.push_back(name.substr(prefix.size()));
    }
    diag_.error(ref.where, fmt::format("{}: unknown cause '{}'", what, r),
                core::did_you_mean(r, known));
    return std::nullopt;
  }

  void add_edge(std::size_t from, std::size_t to, const std::optional<DelayWindow>& delay,
                std::vector<bool> modes, bool wire) {
    GraphEdge e;
    e.from = from;
    e.to = to;
    if (delay) {
      e.min_s = delay->min_s;
      e.max_s = delay->max_s;
      if (std::isinf(e.max_s)) has_unbounded_delay_ = true;
    }
    e.modes = std::move(modes);
    e.wire = wire;
    graph_.edges.push_back(std::move(e));
  }

  void resolve_component(const ComponentDecl& c, const std::string& parent_path,
                         std::size_t /*parent*/) {
    const std::string path = join_path(parent_path, c.id.text);
    auto ci = component_index_.find(path);
    if (ci == component_index_.end() || !declared_.count(&c)) return;  // a duplicate, reported
    for (const auto& n : c.nodes) {
      std::size_t target = kNone;
      const std::string id = join_path(path, n.id.text);
      const std::string what = n.kind == NodeKind::output
                                   ? fmt::format("output '{}'", id)
                                   : fmt::format("{} '{}'",
                                                 n.kind == NodeKind::anomaly ? "anomaly"
                                                 : n.kind == NodeKind::test  ? "test"
                                                                             : "effect",
                                                 id);
      auto it = node_index_.find(id);
      if (n.kind == NodeKind::output) {
        if (it == node_index_.end() || graph_.nodes[it->second].kind != GraphNodeKind::out_port) {
          std::vector<std::string> outs(c.out_ports.size());
          std::transform(c.out_ports.begin(), c.out_ports.end(), outs.begin(),
                         [](const Name& p) { return p.text; });
          const bool is_in = std::any_of(c.in_ports.begin(), c.in_ports.end(),
                                         [&](const Name& p) { return p.text == n.id.text; });
          diag_.error(n.id.where,
                      is_in ? fmt::format("{}: '{}' is an input port; output rules drive output "
                                          "ports",
                                          what, n.id.text)
                            : fmt::format("{}: component '{}' has no output port '{}'", what, path,
                                          n.id.text),
                      is_in ? std::string() : core::did_you_mean(n.id.text, outs));
          continue;
        }
        target = it->second;
        graph_.nodes[target].gate = n.gate;
        graph_.nodes[target].where = n.where;
      } else {
        if (it == node_index_.end()) continue;  // a duplicate, reported
        target = it->second;
        if (graph_.nodes[target].where.line != n.id.where.line ||
            graph_.nodes[target].where.file != n.id.where.file)
          continue;  // the same id declared twice: only the first is resolved
      }
      if (n.causes.empty())
        diag_.error(n.where, fmt::format("{}: expected at least one cause", what));
      // A test's own `modes` say when it is observable (checked where it was declared); its
      // cover is empty outside them, so they need not restrict its edges as well.
      const std::vector<bool> node_mask =
          n.kind == NodeKind::test ? std::vector<bool>() : mode_mask(n.modes, what + " modes");
      for (const auto& cause : n.causes) {
        auto src = resolve_cause(cause.ref, path, what);
        auto mask = cause.modes ? mode_mask(cause.modes, what + " cause modes") : node_mask;
        if (!src) continue;
        if (*src == target && n.kind != NodeKind::output) {
          // A self-loop adds nothing to a least fixed point, but is almost surely a typo.
          diag_.warning(cause.ref.where, fmt::format("{}: lists itself as a cause", what));
        }
        add_edge(*src, target, cause.delay_s ? cause.delay_s : n.delay_s, std::move(mask), false);
      }
      if (n.kind == NodeKind::effect) effect_decls_.emplace_back(graph_.nodes[target].item, &n);
    }
    for (const auto& child : c.components) resolve_component(child, path, ci->second);
    resolve_connections(c.connections, path, ci->second);
  }

  // A connection in component `path` ("" = top level): from a child's output port or this
  // component's `in.<port>`, to a child's input port or this component's `out.<port>`.
  void resolve_connections(const std::vector<ConnectionDecl>& connections, const std::string& path,
                           std::size_t /*component*/) {
    for (const auto& c : connections) {
      auto from = connection_end(c.from, path, true);
      auto to = connection_end(c.to, path, false);
      auto mask = mode_mask(c.modes, "connection modes");
      if (!from || !to) continue;
      add_edge(*from, *to, c.delay_s, std::move(mask), true);
    }
  }

  std::optional<std::size_t> connection_end(const Name& ref, const std::string& path, bool from) {
    const std::string& r = ref.text;
    const char* end = from ? "from" : "to";
    const std::string own = from ? "in." : "out.";
    std::string id;
    bool is_own = false;
    if (!path.empty() && r.starts_with(own)) {
      id = join_path(path, r.substr(own.size()));
      is_own = true;
    } else {
      id = join_path(path, r);
    }
    auto it = node_index_.find(id);
    const bool is_port =
        it != node_index_.end() && (graph_.nodes[it->second].kind == GraphNodeKind::in_port ||
                                    graph_.nodes[it->second].kind == GraphNodeKind::out_port);
    if (!is_port) {
      std::vector<std::string> known;
      const std::string prefix = path.empty() ? "" : path + ".";
      for (const auto& [name, index] : node_index_) {
        const auto k = graph_.nodes[index].kind;
        if ((k == GraphNodeKind::in_port || k == GraphNodeKind::out_port) &&
            name.starts_with(prefix))
          known.push_back(name.substr(prefix.size()));
      }
      diag_.error(
          ref.where,
          fmt::format("connection {}: unknown port '{}'{}", end, r,
                      path.empty() ? std::string() : fmt::format(" in component '{}'", path)),
          core::did_you_mean(r, known));
      return std::nullopt;
    }
    const GraphNode& node = graph_.nodes[it->second];
    const bool child_out = !is_own && node.kind == GraphNodeKind::out_port;
    const bool child_in = !is_own && node.kind == GraphNodeKind::in_port;
    if (is_own) {
      const GraphNodeKind want = from ? GraphNodeKind::in_port : GraphNodeKind::out_port;
      if (node.kind != want) {
        diag_.error(ref.where, fmt::format("connection {}: '{}' is not {} of component '{}'", end,
                                           r, from ? "an input port" : "an output port", path));
        return std::nullopt;
      }
    } else if (from && !child_out) {
      diag_.error(ref.where,
                  fmt::format("connection from: '{}' is an input port; a connection goes from an "
                              "output port{}",
                              r, path.empty() ? "" : " (or this component's in.<port>)"));
      return std::nullopt;
    } else if (!from && !child_in) {
      diag_.error(ref.where,
                  fmt::format("connection to: '{}' is an output port; a connection goes to an "
                              "input port{}",
                              r, path.empty() ? "" : " (or this component's out.<port>)"));
      return std::nullopt;
    }
    if (!is_own && node.component != kNone && model_.components[node.component].id == path) {
      diag_.error(ref.where, fmt::format("connection {}: name this component's own port as "
                                         "'{}{}'",
                                         end, own, r));
      return std::nullopt;
    }
    return it->second;
  }

  // ---- functions -------------------------------------------------------------------------------
  void declare_functions() {
    for (const auto& f : decl_.functions) {
      if (function_index_.count(f.id.text)) {
        diag_.error(f.id.where, fmt::format("duplicate function '{}'", f.id.text));
        continue;
      }
      function_index_[f.id.text] = model_.functions.size();
      function_names_.push_back(f.id.text);
      function_where_.push_back(f.id.where);
      FunctionInfo info;
      info.id = f.id.text;
      info.gate = f.gate;
      model_.functions.push_back(std::move(info));
    }
  }

  std::optional<std::size_t> function(const Name& n, const std::string& what) {
    auto it = function_index_.find(n.text);
    if (it == function_index_.end()) {
      diag_.error(n.where, fmt::format("{}: unknown function '{}'", what, n.text),
                  core::did_you_mean(n.text, function_names_));
      return std::nullopt;
    }
    return it->second;
  }

  std::optional<std::size_t> component(const Name& n, const std::string& what) {
    auto it = component_index_.find(n.text);
    if (it == component_index_.end()) {
      diag_.error(n.where, fmt::format("{}: unknown component '{}'", what, n.text),
                  core::did_you_mean(n.text, component_names_));
      return std::nullopt;
    }
    return it->second;
  }

  void resolve_function_tree() {
    std::vector<bool> seen(model_.functions.size(), false);
    for (const auto& f : decl_.functions) {
      auto self = function_index_.find(f.id.text);
      if (self == function_index_.end() || seen[self->second]) continue;  // duplicate
      seen[self->second] = true;
      FunctionInfo& info = model_.functions[self->second];
      if (!f.children.empty() && !f.implemented_by.empty()) {
        diag_.error(f.id.where, fmt::format("function '{}': a function with sub-functions is not "
                                            "implemented directly (move implemented_by to a leaf)",
                                            f.id.text));
      }
      if (f.gate_given && f.children.empty())
        diag_.error(f.id.where, fmt::format("function '{}': '{}' lists no sub-functions", f.id.text,
                                            f.gate == Gate::all ? "all" : "any"));
      std::set<std::size_t> children;
      for (const auto& child : f.children) {
        auto ci = function(child, fmt::format("function '{}'", f.id.text));
        if (!ci) continue;
        if (!children.insert(*ci).second) {
          diag_.error(child.where, fmt::format("function '{}': sub-function '{}' listed twice",
                                               f.id.text, child.text));
          continue;
        }
        if (*ci == self->second) {
          diag_.error(child.where, fmt::format("function '{}' lists itself as a sub-function "
                                               "(the functions must form a tree)",
                                               f.id.text));
          continue;
        }
        FunctionInfo& c = model_.functions[*ci];
        if (c.parent != kNone) {
          diag_.error(child.where,
                      fmt::format("function '{}' has two parents, '{}' and '{}' (the functions "
                                  "must form a tree)",
                                  child.text, model_.functions[c.parent].id, f.id.text));
          continue;
        }
        c.parent = self->second;
        info.children.push_back(*ci);
      }
      std::set<std::size_t> implementers;
      for (const auto& comp : f.implemented_by) {
        auto c = component(comp, fmt::format("function '{}' implemented_by", f.id.text));
        if (c && implementers.insert(*c).second) info.implemented_by.push_back(*c);
      }
    }
    // With one parent each, the only way not to be a tree is a cycle: follow parents.
    for (std::size_t i = 0; i < model_.functions.size(); ++i) {
      std::vector<std::size_t> chain = {i};
      std::size_t p = model_.functions[i].parent;
      while (p != kNone && p != i && chain.size() <= model_.functions.size()) {
        chain.push_back(p);
        p = model_.functions[p].parent;
      }
      if (p == i && chain.size() > 1 && *std::min_element(chain.begin(), chain.end()) == i) {
        std::string cycle;
        // `chain` follows parents; print it parent → child, as the file writes it.
        cycle = model_.functions[i].id + " → ";
        for (auto it = chain.rbegin(); it + 1 != chain.rend(); ++it)
          cycle += model_.functions[*it].id + " → ";
        cycle += model_.functions[i].id;
        diag_.error(function_where_[i],
                    fmt::format("the function tree has a cycle: {} (the functions must form a "
                                "tree)",
                                cycle));
      }
    }
    function_cyclic_ = diag_.has_errors();  // parents may be cyclic: do not walk them
  }

  void resolve_effects() {
    for (const auto& [ei, decl] : effect_decls_) {
      auto f = function(decl->function,
                        fmt::format("effect '{}'", graph_.nodes[graph_.effects[ei].node].id));
      if (f) graph_.effects[ei].function = *f;
    }
  }

  // ---- impacts, refinements, recoveries
  // -----------------------------------------------------------
  std::optional<std::size_t> fault(const Name& n, const std::string& what) {
    auto it = node_index_.find(n.text);
    if (it != node_index_.end() && graph_.nodes[it->second].kind == GraphNodeKind::fault)
      return graph_.nodes[it->second].item;
    if (it != node_index_.end()) {
      diag_.error(n.where, fmt::format("{}: '{}' is {}, expected a fault", what, n.text,
                                       kind_name(graph_.nodes[it->second].kind)));
      return std::nullopt;
    }
    std::vector<std::string> faults(model_.faults.size());
    std::transform(model_.faults.begin(), model_.faults.end(), faults.begin(),
                   [](const FaultInfo& f) { return f.id; });
    diag_.error(n.where,
                fmt::format("{}: unknown fault '{}' (faults are named by their full "
                            "dotted path)",
                            what, n.text),
                core::did_you_mean(n.text, faults));
    return std::nullopt;
  }

  std::vector<std::size_t> faults(const std::vector<Name>& names, const std::string& what) {
    std::vector<std::size_t> out;
    for (const auto& n : names) {
      auto f = fault(n, what);
      if (!f) continue;
      if (std::find(out.begin(), out.end(), *f) != out.end()) {
        diag_.error(n.where, fmt::format("{}: fault '{}' listed twice", what, n.text));
        continue;
      }
      out.push_back(*f);
    }
    return out;
  }

  std::vector<std::size_t> functions(const std::vector<Name>& names, const std::string& what) {
    std::vector<std::size_t> out;
    for (const auto& n : names)
      if (auto f = function(n, what)) out.push_back(*f);
    return out;
  }

  std::map<std::string, Range> restrictions(const Restrictions& items, const std::string& what) {
    std::map<std::string, Range> out;
    for (const auto& [name, range] : items) {
      auto it = variable_index_.find(name.text);
      if (it == variable_index_.end()) {
        diag_.error(name.where, fmt::format("{}: undeclared variable '{}'", what, name.text),
                    core::did_you_mean(name.text, variable_names_));
        continue;
      }
      const Variable& v = model_.variables[it->second];
      auto check = [&](std::optional<double> bound, const char* which) {
        if (bound && (*bound < v.min || *bound > v.max)) {
          diag_.error(
              range.where,
              fmt::format("{}: {} {} of '{}' is outside its declared range [{}, {}] {}", what,
                          which, *bound, v.id, fmt_number(v.min), fmt_number(v.max), v.unit));
          return false;
        }
        return true;
      };
      if (check(range.min, "min") && check(range.max, "max"))
        out[name.text] = Range{range.min, range.max};
    }
    return out;
  }

  Requirements requirements(const RequirementsDecl& req, const std::string& what) {
    Requirements out;
    for (const auto& m : req.modes)
      if (auto i = mode(m, what + " mode")) out.modes.push_back(*i);
    Restrictions vars = req.variables;
    out.variables = restrictions(vars, what);
    if (req.at_waypoint_tag) out.at_waypoint_tag = req.at_waypoint_tag->text;
    return out;
  }

  void resolve_impacts() {
    for (const auto& d : decl_.impacts) {
      Impact impact;
      impact.faults = faults(d.faults, "impact");
      if (d.faults.empty()) diag_.error(d.where, "impact: expected at least one fault");
      impact.lost = functions(d.lost, "impact lost");
      impact.degraded = functions(d.degraded, "impact degraded");
      impact.restrict = restrictions(d.restrict, "impact restrict");
      if (d.force_mode) {
        if (auto m = mode(*d.force_mode, "impact force_mode")) impact.force_mode = *m;
      }
      model_.impacts.push_back(std::move(impact));
    }
  }

  void resolve_refinements() {
    std::set<std::string> procedure_ids;
    for (const auto& d : decl_.refinements) {
      Refinement r;
      r.group = faults(d.group, "refinement group");
      if (d.group.empty())
        diag_.error(d.where, "refinement: expected at least one fault in 'group'");
      if (d.procedures.empty()) diag_.error(d.where, "refinement: expected at least one procedure");
      for (const auto& p : d.procedures) {
        if (!procedure_ids.insert(p.id.text).second)
          diag_.error(p.id.where, fmt::format("duplicate procedure '{}'", p.id.text));
        Procedure proc;
        proc.id = p.id.text;
        proc.maneuver = p.maneuver;
        proc.duration_s = p.duration_s;
        proc.cost = p.cost;
        proc.max_uses = p.max_uses;
        const std::string what = fmt::format("procedure '{}'", p.id.text);
        for (const auto& t : p.enables) {
          auto it = node_index_.find(t.text);
          if (it == node_index_.end() || graph_.nodes[it->second].kind != GraphNodeKind::test) {
            std::vector<std::string> tests(model_.tests.size());
            std::transform(model_.tests.begin(), model_.tests.end(), tests.begin(),
                           [](const TestInfo& x) { return x.id; });
            diag_.error(t.where,
                        it == node_index_.end()
                            ? fmt::format("{} enables unknown test '{}'", what, t.text)
                            : fmt::format("{} enables '{}', which is {}, not a test", what, t.text,
                                          kind_name(graph_.nodes[it->second].kind)),
                        it == node_index_.end() ? core::did_you_mean(t.text, tests) : "");
            continue;
          }
          const std::size_t ti = graph_.nodes[it->second].item;
          if (!model_.tests[ti].active) {
            diag_.error(t.where,
                        fmt::format("{} enables '{}', which is not an active test", what, t.text),
                        "mark it 'active: true'");
            continue;
          }
          proc.enables.push_back(ti);
          enabled_tests_.insert(ti);
        }
        if (p.enables.empty())
          diag_.error(p.id.where, fmt::format("{}: expected at least one test in 'enables'", what));
        proc.conditions = requirements(p.conditions, what + " requires");
        r.procedures.push_back(std::move(proc));
      }
      model_.refinements.push_back(std::move(r));
    }
  }

  void resolve_recoveries() {
    std::set<std::string> ids;
    for (const auto& d : decl_.recoveries) {
      if (!ids.insert(d.id.text).second)
        diag_.error(d.id.where, fmt::format("duplicate recovery '{}'", d.id.text));
      Recovery r;
      r.id = d.id.text;
      const std::string what = fmt::format("recovery '{}'", d.id.text);
      r.trigger = faults(d.trigger, what + " trigger");
      if (d.trigger.empty())
        diag_.error(d.id.where, what + ": expected at least one trigger fault");
      r.conditions = requirements(d.conditions, what + " requires");
      if (d.result_mode) {
        if (auto m = mode(*d.result_mode, what + " result_mode")) r.result_mode = *m;
      }
      r.restores = functions(d.restores, what + " restores");
      r.restrict = restrictions(d.restrict, what + " restrict");
      r.once = d.once;
      model_.recoveries.push_back(std::move(r));
    }
  }

  // ---- compilation -----------------------------------------------------------------------------
  void build_matrices() {
    const std::size_t modes = model_.modes.size();
    const std::size_t tests = model_.tests.size();
    effect_sets_.assign(graph_.effects.size(), core::Bitset(model_.faults.size()));
    // Modes with the same edges and observable tests share one propagation.
    std::vector<std::vector<bool>> signatures(modes);
    for (std::size_t m = 0; m < modes; ++m) {
      auto& s = signatures[m];
      for (const auto& e : graph_.edges) s.push_back(graph_.edge_in_mode(e, m));
      for (std::size_t t = 0; t < tests; ++t) s.push_back(graph_.test_modes[t][m]);
    }
    for (std::size_t m = 0; m < modes; ++m) {
      ModeMatrix matrix;
      matrix.mode = model_.modes[m];
      std::size_t same = m;
      for (std::size_t k = 0; k < m; ++k)
        if (signatures[k] == signatures[m]) {
          same = k;
          break;
        }
      if (same != m) {
        matrix.observable = model_.matrices[same].observable;
        matrix.cover = model_.matrices[same].cover;
        matrix.windows = model_.matrices[same].windows;
        model_.matrices.push_back(std::move(matrix));
        continue;
      }
      auto sets = propagate(graph_, m, false);
      matrix.observable.resize(tests);
      matrix.cover.reserve(tests);
      for (std::size_t t = 0; t < tests; ++t) {
        matrix.observable[t] = graph_.test_modes[t][m];
        if (matrix.observable[t]) {
          matrix.cover.push_back(std::move(sets[graph_.test_nodes[t]]));
        } else {
          matrix.cover.emplace_back(model_.faults.size());
        }
      }
      for (std::size_t e = 0; e < graph_.effects.size(); ++e)
        effect_sets_[e] |= sets[graph_.effects[e].node];
      sets.clear();
      sets.shrink_to_fit();
      matrix.windows = alarm_windows(graph_, m);
      model_.matrices.push_back(std::move(matrix));
    }
  }

  void build_fault_functions() {
    const std::size_t nf = model_.functions.size();
    model_.fault_functions.assign(model_.faults.size(), {});
    if (nf == 0 || function_cyclic_) return;
    // Leaf functions implemented by each component (directly).
    std::vector<std::vector<std::size_t>> implemented(model_.components.size());
    for (std::size_t f = 0; f < nf; ++f)
      for (std::size_t c : model_.functions[f].implemented_by) implemented[c].push_back(f);
    // Direct effects per fault.
    std::vector<std::vector<std::pair<std::size_t, EffectKind>>> direct(model_.faults.size());
    for (std::size_t e = 0; e < graph_.effects.size(); ++e) {
      if (graph_.effects[e].function == kNone) continue;
      effect_sets_[e].for_each([&](std::size_t fi) {
        direct[fi].emplace_back(graph_.effects[e].function, graph_.effects[e].impact);
      });
    }
    std::vector<std::size_t> depth(nf, 0);
    for (std::size_t f = 0; f < nf; ++f)
      for (std::size_t p = model_.functions[f].parent; p != kNone; p = model_.functions[p].parent)
        ++depth[f];
    // 0 ok, 1 degraded, 2 lost; only the functions a fault touches are visited.
    std::vector<int> status(nf, 0);
    std::vector<bool> affected(nf, false);
    for (std::size_t fi = 0; fi < model_.faults.size(); ++fi) {
      std::vector<std::size_t> touched;
      auto mark = [&](std::size_t f, int s) {
        status[f] = std::max(status[f], s);
        if (!affected[f]) {
          affected[f] = true;
          touched.push_back(f);
        }
      };
      if (!fault_partial_[fi]) {
        for (std::size_t c = model_.faults[fi].component; c != kNone;
             c = model_.components[c].parent)
          for (std::size_t f : implemented[c]) mark(f, 2);
      }
      for (const auto& [f, kind] : direct[fi]) mark(f, kind == EffectKind::lost ? 2 : 1);
      if (touched.empty()) continue;
      // Add every ancestor, then evaluate deepest first so children are final before parents.
      for (std::size_t i = 0; i < touched.size(); ++i) {
        const std::size_t p = model_.functions[touched[i]].parent;
        if (p != kNone && !affected[p]) {
          affected[p] = true;
          touched.push_back(p);
        }
      }
      std::sort(touched.begin(), touched.end(), [&](std::size_t a, std::size_t b) {
        return depth[a] != depth[b] ? depth[a] > depth[b] : a < b;
      });
      for (std::size_t f : touched) {
        const auto& info = model_.functions[f];
        if (info.children.empty()) continue;
        bool all_lost = true, any_hit = false, any_lost = false;
        for (std::size_t c : info.children) {
          all_lost = all_lost && status[c] == 2;
          any_lost = any_lost || status[c] == 2;
          any_hit = any_hit || status[c] > 0;
        }
        const int from_children = info.gate == Gate::all ? (any_lost  ? 2
                                                            : any_hit ? 1
                                                                      : 0)
                                                         : (all_lost  ? 2
                                                            : any_hit ? 1
                                                                      : 0);
        status[f] = std::max(status[f], from_children);
      }
      std::sort(touched.begin(), touched.end());
      FaultFunctions& out = model_.fault_functions[fi];
      for (std::size_t f : touched) {
        if (status[f] == 2) out.lost.push_back(f);
        if (status[f] == 1) out.degraded.push_back(f);
        status[f] = 0;
        affected[f] = false;
      }
    }
  }

  void soundness_warnings() {
    const std::size_t nf = model_.faults.size();
    const std::size_t nt = model_.tests.size();
    std::vector<bool> detected(nf, false), reached(nt, false);
    for (const auto& m : model_.matrices)
      for (std::size_t t = 0; t < nt; ++t) {
        if (!m.observable[t] || m.cover[t].none()) continue;
        reached[t] = true;
        m.cover[t].for_each([&](std::size_t f) { detected[f] = true; });
      }
    for (std::size_t t = 0; t < nt; ++t) {
      if (!reached[t])
        diag_.warning(test_where_[t], fmt::format("test '{}' can never fail: no fault reaches it "
                                                  "in a mode where it is observable",
                                                  model_.tests[t].id));
      if (model_.tests[t].active && !enabled_tests_.count(t))
        diag_.warning(test_where_[t], fmt::format("active test '{}' is enabled by no procedure, "
                                                  "so it is never observed",
                                                  model_.tests[t].id));
    }
    for (std::size_t f = 0; f < nf; ++f)
      if (!detected[f])
        diag_.warning(graph_.nodes[graph_.fault_nodes[f]].where,
                      fmt::format("fault '{}' reaches no test in any mode: it is undetectable",
                                  model_.faults[f].id));
    // Faults with identical non-zero rows in a mode: no test of that mode, passive or active,
    // can tell them apart (all-zero rows are the undetectable case above). One warning per
    // group, naming every mode in which it stays together.
    std::map<std::vector<std::size_t>, std::vector<std::string>> together;
    for (const auto& m : model_.matrices) {
      std::vector<std::vector<std::size_t>> rows(nf);
      for (std::size_t t = 0; t < nt; ++t)
        if (m.observable[t]) m.cover[t].for_each([&](std::size_t f) { rows[f].push_back(t); });
      std::map<std::vector<std::size_t>, std::vector<std::size_t>> groups;
      for (std::size_t f = 0; f < nf; ++f)
        if (!rows[f].empty()) groups[rows[f]].push_back(f);
      for (auto& [row, members] : groups)
        if (members.size() > 1) together[members].push_back(m.mode);
    }
    for (const auto& [members, modes] : together) {
      std::string names, mode_list;
      for (std::size_t f : members)
        names += (names.empty() ? "'" : ", '") + model_.faults[f].id + "'";
      for (const auto& m : modes) mode_list += (mode_list.empty() ? "" : ", ") + m;
      diag_.warning(graph_.nodes[graph_.fault_nodes[members.front()]].where,
                    fmt::format("faults {} have identical D-matrix rows in mode{} {}: no test of "
                                "that mode, passive or active, tells them apart",
                                names, modes.size() > 1 ? "s" : "", mode_list));
    }
    // A test that can pass although a fault it covers is present: the alarm may come
    // arbitrarily late (an unbounded delay on the way), so a PASS would wrongly exonerate.
    if (has_unbounded_delay_) {
      std::map<std::size_t, std::pair<std::set<std::size_t>, std::vector<std::string>>> unbounded;
      for (const auto& m : model_.matrices)
        for (const auto& w : m.windows)
          if (std::isinf(w.latest_s)) {
            auto& [fs, modes] = unbounded[w.test];
            fs.insert(w.fault);
            if (modes.empty() || modes.back() != m.mode) modes.push_back(m.mode);
          }
      for (const auto& [t, entry] : unbounded) {
        std::string names, modes;
        for (std::size_t f : entry.first)
          names += (names.empty() ? "'" : ", '") + model_.faults[f].id + "'";
        for (const auto& m : entry.second) modes += (modes.empty() ? "" : ", ") + m;
        diag_.warning(test_where_[t],
                      fmt::format("test '{}' can pass while {} is present (modes: {}): its alarm "
                                  "has no latest time (an unbounded delay on the way), so a PASS "
                                  "must not exonerate it",
                                  model_.tests[t].id, names, modes),
                      "bound the delay");
      }
    }
    // A refinement procedure that cannot split its group in any mode it may run in.
    for (std::size_t r = 0; r < model_.refinements.size(); ++r) {
      const auto& ref = model_.refinements[r];
      for (const auto& p : ref.procedures) {
        bool splits = false;
        for (std::size_t m = 0; m < model_.modes.size() && !splits; ++m) {
          if (!p.conditions.modes.empty() &&
              std::find(p.conditions.modes.begin(), p.conditions.modes.end(), m) ==
                  p.conditions.modes.end())
            continue;
          const auto& matrix = model_.matrices[m];
          for (std::size_t t : p.enables) {
            if (!matrix.observable[t]) continue;
            std::size_t in = 0;
            for (std::size_t f : ref.group) in += matrix.cover[t].test(f) ? 1 : 0;
            if (in > 0 && in < ref.group.size()) splits = true;
          }
        }
        if (!splits && ref.group.size() > 1)
          diag_.warning(decl_.refinements[r].where,
                        fmt::format("procedure '{}' cannot split its group: none of its tests "
                                    "covers some but not all of the group's faults in a mode "
                                    "where it may run",
                                    p.id));
      }
    }
  }

  const ModelDecl& decl_;
  core::Diagnostics& diag_;
  CompiledModel model_;
  PropagationGraph graph_;
  std::set<const ComponentDecl*> declared_;
  std::map<std::string, std::size_t> mode_index_, variable_index_, component_index_,
      function_index_;
  std::unordered_map<std::string, std::size_t> node_index_;
  std::vector<std::string> node_names_, component_names_, function_names_, variable_names_;
  std::vector<core::SourceLocation> test_where_, function_where_;
  std::vector<bool> fault_partial_;
  std::vector<std::pair<std::size_t, const NodeDecl*>> effect_decls_;
  std::vector<core::Bitset> effect_sets_;
  std::set<std::size_t> enabled_tests_;
  bool has_unbounded_delay_ = false;
  bool function_cyclic_ = false;
};

}  // namespace

core::Result<Compilation> compile(const ModelDecl& decl, core::Diagnostics& diagnostics) {
  return Compiler(decl, diagnostics).run();
}

}  // namespace haven::fml
