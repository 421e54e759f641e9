#include "haven/fml/parse.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"

namespace haven::fml {

bool is_identifier(std::string_view text) {
  if (text.empty() || text[0] < 'a' || text[0] > 'z') return false;
  return std::all_of(text.begin(), text.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

IncludeReader disk_include_reader() {
  return [](const std::filesystem::path& path) { return core::read_text_file(path); };
}

namespace {

// A dotted reference: identifiers joined by '.'.
bool is_reference(std::string_view text) {
  if (text.empty()) return false;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = text.find('.', start);
    const std::string_view part =
        text.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start);
    if (!is_identifier(part)) return false;
    if (dot == std::string_view::npos) return true;
    start = dot + 1;
  }
}

// Upper bound on the YAML elements one load walks: aliases let a small file name the same
// subtree many times, and the walk must stay bounded on hostile input. Without aliases every
// element takes at least two bytes of text, so a budget of twice the text size (plus a little)
// never stops an honest file.
constexpr std::size_t kBudgetPerByte = 2;
constexpr std::size_t kBudgetBase = 1000;
constexpr int kMaxComponentDepth = 64;

// Walks the YAML tree of one file, filling declarations and reporting problems.
class Reader {
 public:
  Reader(std::string file, core::Diagnostics& diagnostics, std::size_t& budget)
      : file_(std::move(file)), diagnostics_(diagnostics), budget_(budget) {}

  core::SourceLocation at(const YAML::Node& node) const {
    const YAML::Mark mark = node.Mark();
    if (mark.is_null() || mark.line < 0) return {file_, 0, 0};
    return {file_, static_cast<std::uint32_t>(mark.line + 1),
            static_cast<std::uint32_t>(mark.column + 1)};
  }

  void error(const core::SourceLocation& where, std::string message, std::string hint = {}) {
    diagnostics_.error(where, std::move(message), std::move(hint));
  }

  bool spend() {
    if (budget_ == 0) return false;
    if (--budget_ == 0)
      error({file_, 0, 0},
            "too many YAML elements for the size of the text (aliases expanding "
            "without bound?); stopped reading");
    return budget_ > 0;
  }

  static const char* type_name(const YAML::Node& node) {
    if (node.IsMap()) return "a map";
    if (node.IsSequence()) return "a list";
    if (node.IsNull()) return "nothing";
    return "a scalar";
  }

  // Iterates the keys of a map, reporting non-scalar keys, unknown keys (with the closest
  // allowed key) and duplicate keys; calls f(key, value, key_location) for each good key.
  template <typename F>
  bool for_each_key(const YAML::Node& map, const std::string& what,
                    const std::vector<std::string>& allowed, F&& f) {
    if (!map.IsMap()) {
      error(at(map), fmt::format("{}: expected a map, found {}", what, type_name(map)));
      return false;
    }
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (!spend()) return false;
      const YAML::Node key = it->first;
      if (!key.IsScalar()) {
        error(at(key), fmt::format("{}: expected a key name, found {}", what, type_name(key)));
        continue;
      }
      const std::string& name = key.Scalar();
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        std::string hint = core::did_you_mean(name, allowed);
        if (hint.empty()) hint = "expected one of: " + join(allowed);
        error(at(key), fmt::format("{}: unknown key '{}'", what, name), hint);
        continue;
      }
      if (!seen.insert(name).second) {
        error(at(key), fmt::format("{}: duplicate key '{}'", what, name));
        continue;
      }
      f(name, it->second, at(key));
    }
    return true;
  }

  static std::string join(const std::vector<std::string>& items) {
    std::string out;
    for (const auto& s : items) {
      if (!out.empty()) out += ", ";
      out += s;
    }
    return out;
  }

  std::optional<std::string> scalar(const YAML::Node& node, const std::string& what) {
    if (!node.IsScalar()) {
      error(at(node), fmt::format("{}: expected a scalar, found {}", what, type_name(node)));
      return std::nullopt;
    }
    return node.Scalar();
  }

  // An identifier `[a-z][a-z0-9_]*`.
  std::optional<Name> identifier(const YAML::Node& node, const std::string& what) {
    auto text = scalar(node, what);
    if (!text) return std::nullopt;
    if (!is_identifier(*text)) {
      error(at(node),
            fmt::format("{}: '{}' is not a valid name (expected [a-z][a-z0-9_]*)", what, *text));
      return std::nullopt;
    }
    return Name{*text, at(node)};
  }

  // A reference: identifiers joined by dots.
  std::optional<Name> reference(const YAML::Node& node, const std::string& what) {
    auto text = scalar(node, what);
    if (!text) return std::nullopt;
    if (!is_reference(*text)) {
      error(at(node),
            fmt::format("{}: '{}' is not a valid reference (expected names [a-z][a-z0-9_]* "
                        "joined by '.')",
                        what, *text));
      return std::nullopt;
    }
    return Name{*text, at(node)};
  }

  std::optional<double> number(const YAML::Node& node, const std::string& what) {
    double value = 0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, value) || std::isnan(value)) {
      error(at(node), fmt::format("{}: expected a number, found {}", what,
                                  node.IsScalar() ? "'" + node.Scalar() + "'" : type_name(node)));
      return std::nullopt;
    }
    return value;
  }

  std::optional<double> finite_number(const YAML::Node& node, const std::string& what) {
    auto value = number(node, what);
    if (value && !std::isfinite(*value)) {
      error(at(node), fmt::format("{}: expected a finite number", what));
      return std::nullopt;
    }
    return value;
  }

  std::optional<bool> boolean(const YAML::Node& node, const std::string& what) {
    bool value = false;
    if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
      error(at(node), fmt::format("{}: expected true or false, found {}", what,
                                  node.IsScalar() ? "'" + node.Scalar() + "'" : type_name(node)));
      return std::nullopt;
    }
    return value;
  }

  std::string text(const YAML::Node& node, const std::string& what) {
    auto s = scalar(node, what);
    return s ? *s : std::string();
  }

  // A list; calls f(item, index) for each element.
  template <typename F>
  void for_each_item(const YAML::Node& node, const std::string& what, F&& f) {
    if (!node.IsSequence()) {
      if (node.IsNull()) return;  // `key:` with nothing: an empty list
      std::string hint = node.IsScalar() ? "write a list: [" + node.Scalar() + "]" : "";
      error(at(node), fmt::format("{}: expected a list, found {}", what, type_name(node)), hint);
      return;
    }
    std::size_t i = 0;
    for (const auto& item : node) {
      if (!spend()) return;
      f(item, i++);
    }
  }

  std::vector<Name> identifiers(const YAML::Node& node, const std::string& what) {
    std::vector<Name> out;
    for_each_item(node, what, [&](const YAML::Node& item, std::size_t) {
      if (auto n = identifier(item, what)) out.push_back(std::move(*n));
    });
    return out;
  }

  std::vector<Name> references(const YAML::Node& node, const std::string& what) {
    std::vector<Name> out;
    for_each_item(node, what, [&](const YAML::Node& item, std::size_t) {
      if (auto n = reference(item, what)) out.push_back(std::move(*n));
    });
    return out;
  }

  // `delay_s: [min, max]` or `delay_s: d` (a fixed delay), seconds, 0 ≤ min ≤ max ≤ .inf.
  std::optional<DelayWindow> delay(const YAML::Node& node, const std::string& what) {
    DelayWindow w;
    if (node.IsScalar()) {
      auto d = number(node, what);
      if (!d) return std::nullopt;
      w.min_s = w.max_s = *d;
    } else if (node.IsSequence() && node.size() == 2) {
      auto lo = number(node[0], what + " min");
      auto hi = number(node[1], what + " max");
      if (!lo || !hi) return std::nullopt;
      w.min_s = *lo;
      w.max_s = *hi;
    } else {
      error(at(node), fmt::format("{}: expected [min, max] seconds, found {}", what,
                                  node.IsSequence() ? fmt::format("a list of {}", node.size())
                                                    : std::string(type_name(node))));
      return std::nullopt;
    }
    if (w.min_s < 0 || !std::isfinite(w.min_s)) {
      error(at(node),
            fmt::format("{}: the minimum delay must be finite and ≥ 0, found {}", what, w.min_s));
      return std::nullopt;
    }
    if (w.max_s < w.min_s) {
      error(at(node), fmt::format("{}: the maximum delay {} is below the minimum {}", what, w.max_s,
                                  w.min_s));
      return std::nullopt;
    }
    return w;
  }

  // `{min: a, max: b}` with at least one bound, min ≤ max.
  std::optional<RangeDecl> range(const YAML::Node& node, const std::string& what) {
    RangeDecl r;
    r.where = at(node);
    bool ok = for_each_key(node, what, {"min", "max"},
                           [&](const std::string& key, const YAML::Node& value, auto) {
                             auto v = finite_number(value, what + " " + key);
                             if (key == "min") r.min = v;
                             if (key == "max") r.max = v;
                           });
    if (!ok) return std::nullopt;
    if (!r.min && !r.max) {
      error(r.where, fmt::format("{}: expected 'min' and/or 'max'", what));
      return std::nullopt;
    }
    if (r.min && r.max && *r.min > *r.max) {
      error(r.where, fmt::format("{}: min {} is above max {}", what, *r.min, *r.max));
      return std::nullopt;
    }
    return r;
  }

  Restrictions restrictions(const YAML::Node& node, const std::string& what) {
    Restrictions out;
    if (!node.IsMap()) {
      error(at(node), fmt::format("{}: expected a map of variable → {{min, max}}, found {}", what,
                                  type_name(node)));
      return out;
    }
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!spend()) return out;
      auto name = identifier(it->first, what + " variable");
      if (!name) continue;
      if (!seen.insert(name->text).second) {
        error(name->where, fmt::format("{}: duplicate variable '{}'", what, name->text));
        continue;
      }
      if (auto r = range(it->second, fmt::format("{} '{}'", what, name->text)))
        out.emplace_back(std::move(*name), std::move(*r));
    }
    return out;
  }

  // `requires`: mode, at_waypoint_tag, and variable ranges.
  RequirementsDecl requirements(const YAML::Node& node, const std::string& what) {
    RequirementsDecl req;
    if (!node.IsMap()) {
      error(at(node), fmt::format("{}: expected a map, found {}", what, type_name(node)));
      return req;
    }
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!spend()) return req;
      auto key = identifier(it->first, what + " key");
      if (!key) continue;
      if (!seen.insert(key->text).second) {
        error(key->where, fmt::format("{}: duplicate key '{}'", what, key->text));
        continue;
      }
      const YAML::Node value = it->second;
      if (key->text == "mode" || key->text == "modes") {
        if (value.IsScalar()) {
          if (auto m = identifier(value, what + " mode")) req.modes.push_back(*m);
        } else {
          req.modes = identifiers(value, what + " mode");
        }
      } else if (key->text == "at_waypoint_tag") {
        req.at_waypoint_tag = identifier(value, what + " at_waypoint_tag");
      } else if (auto r = range(value, fmt::format("{} '{}'", what, key->text))) {
        req.variables.emplace_back(std::move(*key), std::move(*r));
      }
    }
    return req;
  }

  std::optional<std::vector<Name>> modes(const YAML::Node& node, const std::string& what) {
    return identifiers(node, what);
  }

  Gate gate(const YAML::Node& node, const std::string& what) {
    auto s = scalar(node, what);
    if (!s) return Gate::any;
    if (*s == "or" || *s == "any") return Gate::any;
    if (*s == "and" || *s == "all") return Gate::all;
    error(at(node), fmt::format("{}: expected 'or' or 'and', found '{}'", what, *s));
    return Gate::any;
  }

  void causes(const YAML::Node& node, const std::string& what, std::vector<CauseDecl>& out) {
    for_each_item(node, what, [&](const YAML::Node& item, std::size_t) {
      if (item.IsMap()) {
        CauseDecl cause;
        bool has_ref = false;
        for_each_key(item, what, {"ref", "delay_s", "modes"},
                     [&](const std::string& key, const YAML::Node& value, auto) {
                       if (key == "ref") {
                         if (auto r = reference(value, what)) cause.ref = *r;
                         has_ref = true;
                       } else if (key == "delay_s") {
                         cause.delay_s = delay(value, what + " delay_s");
                       } else {
                         cause.modes = modes(value, what + " modes");
                       }
                     });
        if (!has_ref) error(at(item), fmt::format("{}: missing key 'ref'", what));
        if (!cause.ref.text.empty()) out.push_back(std::move(cause));
      } else if (auto r = reference(item, what)) {
        out.push_back(CauseDecl{std::move(*r), std::nullopt, std::nullopt});
      }
    });
  }

  void fault(const YAML::Node& node, const std::string& where_text, ComponentDecl& component) {
    FaultDecl f;
    if (node.IsScalar()) {
      if (auto id = identifier(node, where_text + " fault")) {
        f.id = *id;
        component.faults.push_back(std::move(f));
      }
      return;
    }
    bool has_id = false;
    for_each_key(
        node, where_text + " fault", {"id", "prior", "partial", "description"},
        [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == "id") {
            has_id = true;
            if (auto id = identifier(value, "fault id")) f.id = *id;
          } else if (key == "prior") {
            auto p = finite_number(value, "fault prior");
            if (p && (*p < 0 || *p > 1)) {
              error(at(value),
                    fmt::format("fault prior: expected a probability in [0, 1], found {}", *p));
            } else {
              f.prior = p;
            }
          } else if (key == "partial") {
            f.partial = boolean(value, "fault partial").value_or(false);
          } else {
            f.description = text(value, "fault description");
          }
        });
    if (!has_id && node.IsMap()) error(at(node), where_text + " fault: missing key 'id'");
    if (!f.id.text.empty()) component.faults.push_back(std::move(f));
  }

  void node_decl(const YAML::Node& node, NodeKind kind, const std::string& where_text,
                 ComponentDecl& component) {
    static const char* kKindNames[] = {"anomaly", "test", "effect", "output"};
    const std::string what = where_text + " " + kKindNames[static_cast<int>(kind)];
    std::vector<std::string> allowed = {"causes", "gate", "delay_s", "modes", "description"};
    const std::string id_key = kind == NodeKind::output ? "port" : "id";
    allowed.push_back(id_key);
    if (kind == NodeKind::test) {
      allowed.push_back("active");
      allowed.push_back("latching");
    }
    if (kind == NodeKind::effect) {
      allowed.push_back("function");
      allowed.push_back("impact");
    }
    NodeDecl d;
    d.kind = kind;
    d.where = at(node);
    bool has_id = false, has_causes = false, has_function = false;
    bool ok = for_each_key(
        node, what, allowed, [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == id_key) {
            has_id = true;
            if (auto id = identifier(value, what + " " + id_key)) d.id = *id;
          } else if (key == "causes") {
            has_causes = true;
            causes(value, what + " causes", d.causes);
          } else if (key == "gate") {
            d.gate = gate(value, what + " gate");
          } else if (key == "delay_s") {
            d.delay_s = delay(value, what + " delay_s");
          } else if (key == "modes") {
            d.modes = modes(value, what + " modes");
          } else if (key == "active") {
            d.active = boolean(value, what + " active").value_or(false);
          } else if (key == "latching") {
            d.latching = boolean(value, what + " latching").value_or(false);
          } else if (key == "function") {
            has_function = true;
            if (auto f = identifier(value, what + " function")) d.function = *f;
          } else if (key == "impact") {
            auto s = scalar(value, what + " impact");
            if (s && *s == "lost") {
              d.impact = EffectKind::lost;
            } else if (s && *s == "degraded") {
              d.impact = EffectKind::degraded;
            } else if (s) {
              error(at(value),
                    fmt::format("{} impact: expected 'lost' or 'degraded', found '{}'", what, *s));
            }
          } else {
            d.description = text(value, what + " description");
          }
        });
    if (!ok) return;
    if (!has_id) error(d.where, fmt::format("{}: missing key '{}'", what, id_key));
    if (!has_causes) error(d.where, fmt::format("{}: missing key 'causes'", what));
    if (kind == NodeKind::effect && !has_function)
      error(d.where, fmt::format("{}: missing key 'function'", what));
    if (!d.id.text.empty()) component.nodes.push_back(std::move(d));
  }

  std::optional<ConnectionDecl> connection(const YAML::Node& node, const std::string& what) {
    ConnectionDecl c;
    c.where = at(node);
    bool ok = for_each_key(node, what, {"from", "to", "delay_s", "modes", "description"},
                           [&](const std::string& key, const YAML::Node& value, auto) {
                             if (key == "from") {
                               if (auto r = reference(value, what + " from")) c.from = *r;
                             } else if (key == "to") {
                               if (auto r = reference(value, what + " to")) c.to = *r;
                             } else if (key == "delay_s") {
                               c.delay_s = delay(value, what + " delay_s");
                             } else if (key == "modes") {
                               c.modes = modes(value, what + " modes");
                             } else {
                               text(value, what + " description");
                             }
                           });
    if (!ok) return std::nullopt;
    if (!node["from"]) error(c.where, what + ": missing key 'from'");
    if (!node["to"]) error(c.where, what + ": missing key 'to'");
    if (c.from.text.empty() || c.to.text.empty()) return std::nullopt;
    return c;
  }

  void component(const YAML::Node& node, std::vector<ComponentDecl>& out, int depth) {
    if (depth > kMaxComponentDepth) {
      error(at(node), fmt::format("components nested deeper than {} levels", kMaxComponentDepth));
      return;
    }
    ComponentDecl c;
    c.id.where = at(node);
    bool has_id = false;
    // The id first, so that every later message can name the component.
    if (node.IsMap() && node["id"]) {
      has_id = true;
      if (auto id = identifier(node["id"], "component id")) c.id = *id;
    }
    const std::string what =
        c.id.text.empty() ? std::string("component") : fmt::format("component '{}'", c.id.text);
    bool ok = for_each_key(
        node, what,
        {"id", "description", "ports", "faults", "anomalies", "tests", "effects", "outputs",
         "components", "connections"},
        [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == "id") return;
          if (key == "description") {
            c.description = text(value, what + " description");
          } else if (key == "ports") {
            for_each_key(value, what + " ports", {"in", "out"},
                         [&](const std::string& dir, const YAML::Node& list, auto) {
                           auto names = identifiers(list, what + " " + dir + " port");
                           auto& target = dir == "in" ? c.in_ports : c.out_ports;
                           target.insert(target.end(), names.begin(), names.end());
                         });
          } else if (key == "faults") {
            for_each_item(value, what + " faults",
                          [&](const YAML::Node& item, std::size_t) { fault(item, what, c); });
          } else if (key == "anomalies" || key == "tests" || key == "effects" || key == "outputs") {
            const NodeKind kind = key == "anomalies" ? NodeKind::anomaly
                                  : key == "tests"   ? NodeKind::test
                                  : key == "effects" ? NodeKind::effect
                                                     : NodeKind::output;
            for_each_item(value, what + " " + key, [&](const YAML::Node& item, std::size_t) {
              node_decl(item, kind, what, c);
            });
          } else if (key == "components") {
            for_each_item(value, what + " components", [&](const YAML::Node& item, std::size_t) {
              component(item, c.components, depth + 1);
            });
          } else if (key == "connections") {
            for_each_item(value, what + " connections", [&](const YAML::Node& item, std::size_t) {
              if (auto conn = connection(item, what + " connection"))
                c.connections.push_back(std::move(*conn));
            });
          }
        });
    if (!ok) return;
    if (!has_id) {
      error(c.id.where, "component: missing key 'id'");
      return;
    }
    if (!c.id.text.empty()) out.push_back(std::move(c));
  }

  void function(const YAML::Node& node, std::vector<FunctionDecl>& out) {
    FunctionDecl f;
    f.id.where = at(node);
    bool has_id = false;
    const std::string what = "function";
    bool ok = for_each_key(node, what, {"id", "all", "any", "implemented_by", "description"},
                           [&](const std::string& key, const YAML::Node& value, auto where) {
                             if (key == "id") {
                               has_id = true;
                               if (auto id = identifier(value, "function id")) f.id = *id;
                             } else if (key == "all" || key == "any") {
                               if (f.gate_given) {
                                 error(where, "function: give either 'all' or 'any', not both");
                                 return;
                               }
                               f.gate_given = true;
                               f.gate = key == "all" ? Gate::all : Gate::any;
                               f.children = identifiers(value, "function " + key);
                             } else if (key == "implemented_by") {
                               f.implemented_by = references(value, "function implemented_by");
                             } else {
                               f.description = text(value, "function description");
                             }
                           });
    if (!ok) return;
    if (!has_id) error(f.id.where, "function: missing key 'id'");
    if (!f.id.text.empty()) out.push_back(std::move(f));
  }

  void impact(const YAML::Node& node, std::vector<ImpactDecl>& out) {
    ImpactDecl d;
    d.where = at(node);
    bool has_faults = false;
    bool ok = for_each_key(
        node, "impact", {"faults", "functions", "restrict", "force_mode", "description"},
        [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == "faults") {
            has_faults = true;
            d.faults = references(value, "impact faults");
          } else if (key == "functions") {
            for_each_key(value, "impact functions", {"lost", "degraded"},
                         [&](const std::string& k, const YAML::Node& list, auto) {
                           (k == "lost" ? d.lost : d.degraded) =
                               identifiers(list, "impact functions " + k);
                         });
          } else if (key == "restrict") {
            d.restrict = restrictions(value, "impact restrict");
          } else if (key == "force_mode") {
            d.force_mode = identifier(value, "impact force_mode");
          } else {
            d.description = text(value, "impact description");
          }
        });
    if (!ok) return;
    if (!has_faults) error(d.where, "impact: missing key 'faults'");
    out.push_back(std::move(d));
  }

  void procedure(const YAML::Node& node, std::vector<ProcedureDecl>& out) {
    ProcedureDecl p;
    p.id.where = at(node);
    bool has_id = false;
    bool ok = for_each_key(
        node, "procedure",
        {"id", "maneuver", "duration_s", "enables", "requires", "cost", "max_uses", "description"},
        [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == "id") {
            has_id = true;
            if (auto id = identifier(value, "procedure id")) p.id = *id;
          } else if (key == "maneuver") {
            for_each_key(value, "procedure maneuver", {"climb_m", "hold_s"},
                         [&](const std::string& k, const YAML::Node& v, auto) {
                           auto x = finite_number(v, "maneuver " + k);
                           if (!x) return;
                           if (k == "hold_s" && *x < 0) {
                             error(at(v),
                                   fmt::format("maneuver hold_s: expected ≥ 0, found {}", *x));
                             return;
                           }
                           (k == "climb_m" ? p.maneuver.climb_m : p.maneuver.hold_s) = *x;
                         });
          } else if (key == "duration_s" || key == "cost") {
            auto x = finite_number(value, "procedure " + key);
            if (x && *x < 0) {
              error(at(value), fmt::format("procedure {}: expected ≥ 0, found {}", key, *x));
            } else if (x) {
              (key == "cost" ? p.cost : p.duration_s) = *x;
            }
          } else if (key == "max_uses") {
            auto x = finite_number(value, "procedure max_uses");
            if (x && (*x < 0 || *x != std::floor(*x) || *x > 1e9)) {
              error(at(value), "procedure max_uses: expected a whole number ≥ 0");
            } else if (x) {
              p.max_uses = static_cast<std::uint32_t>(*x);
            }
          } else if (key == "enables") {
            p.enables = references(value, "procedure enables");
          } else if (key == "requires") {
            p.conditions = requirements(value, "procedure requires");
          } else {
            p.description = text(value, "procedure description");
          }
        });
    if (!ok) return;
    if (!has_id) error(p.id.where, "procedure: missing key 'id'");
    if (!p.id.text.empty()) out.push_back(std::move(p));
  }

  void refinement(const YAML::Node& node, std::vector<RefinementDecl>& out) {
    RefinementDecl r;
    r.where = at(node);
    bool has_group = false;
    bool ok = for_each_key(node, "refinement", {"group", "procedures", "description"},
                           [&](const std::string& key, const YAML::Node& value, auto) {
                             if (key == "group") {
                               has_group = true;
                               r.group = references(value, "refinement group");
                             } else if (key == "procedures") {
                               for_each_item(value, "refinement procedures",
                                             [&](const YAML::Node& item, std::size_t) {
                                               procedure(item, r.procedures);
                                             });
                             } else {
                               text(value, "refinement description");
                             }
                           });
    if (!ok) return;
    if (!has_group) error(r.where, "refinement: missing key 'group'");
    out.push_back(std::move(r));
  }

  void recovery(const YAML::Node& node, std::vector<RecoveryDecl>& out) {
    RecoveryDecl r;
    r.id.where = at(node);
    bool has_id = false, has_trigger = false;
    bool ok = for_each_key(
        node, "recovery",
        {"id", "trigger", "requires", "result_mode", "restores", "restrict", "once", "description"},
        [&](const std::string& key, const YAML::Node& value, auto) {
          if (key == "id") {
            has_id = true;
            if (auto id = identifier(value, "recovery id")) r.id = *id;
          } else if (key == "trigger") {
            has_trigger = true;
            r.trigger = references(value, "recovery trigger");
          } else if (key == "requires") {
            r.conditions = requirements(value, "recovery requires");
          } else if (key == "result_mode") {
            r.result_mode = identifier(value, "recovery result_mode");
          } else if (key == "restores") {
            r.restores = identifiers(value, "recovery restores");
          } else if (key == "restrict") {
            r.restrict = restrictions(value, "recovery restrict");
          } else if (key == "once") {
            r.once = boolean(value, "recovery once").value_or(false);
          } else {
            r.description = text(value, "recovery description");
          }
        });
    if (!ok) return;
    if (!has_id) error(r.id.where, "recovery: missing key 'id'");
    if (!has_trigger) error(r.id.where, "recovery: missing key 'trigger'");
    if (!r.id.text.empty()) out.push_back(std::move(r));
  }

  void variables(const YAML::Node& node, std::vector<VariableDecl>& out) {
    if (!node.IsMap()) {
      error(at(node),
            fmt::format("variables: expected a map of name → {{unit, min, max}}, found {}",
                        type_name(node)));
      return;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!spend()) return;
      auto id = identifier(it->first, "variable name");
      if (!id) continue;
      VariableDecl v;
      v.id = *id;
      const std::string what = fmt::format("variable '{}'", id->text);
      bool has_unit = false;
      bool ok = for_each_key(it->second, what, {"unit", "min", "max", "description"},
                             [&](const std::string& key, const YAML::Node& value, auto) {
                               if (key == "unit") {
                                 has_unit = true;
                                 v.unit = text(value, what + " unit");
                               } else if (key == "min") {
                                 v.min = number(value, what + " min");
                               } else if (key == "max") {
                                 v.max = number(value, what + " max");
                               } else {
                                 v.description = text(value, what + " description");
                               }
                             });
      if (!ok) continue;
      if (!has_unit) error(v.id.where, what + ": missing key 'unit'");
      if (v.min && v.max && *v.min > *v.max) {
        error(v.id.where, fmt::format("{}: min {} is above max {}", what, *v.min, *v.max));
        continue;
      }
      out.push_back(std::move(v));
    }
  }

 private:
  std::string file_;
  core::Diagnostics& diagnostics_;
  std::size_t& budget_;
};

class Loader {
 public:
  Loader(core::Diagnostics& diagnostics, const IncludeReader& read_include)
      : diagnostics_(diagnostics), read_include_(read_include) {}

  // Parses one file's text into `model`. Returns false on a YAML syntax error (then `syntax_`
  // holds it).
  bool load(std::string_view text, const std::string& file_name, bool is_root, ModelDecl& model) {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::Exception& e) {
      core::SourceLocation where{file_name, 0, 0};
      if (!e.mark.is_null() && e.mark.line >= 0) {
        where.line = static_cast<std::uint32_t>(e.mark.line + 1);
        where.column = static_cast<std::uint32_t>(e.mark.column + 1);
      }
      syntax_.error(where, "YAML syntax error: " + e.msg);
      return false;
    }
    model.files.push_back(file_name);
    if (budget_ > 0) budget_ += text.size() * kBudgetPerByte + kBudgetBase;
    Reader r(file_name, diagnostics_, budget_);
    if (!root.IsMap()) {
      r.error(r.at(root),
              fmt::format("expected a map of FML keys (fml, system, modes, "
                          "components, …) at the top of the file, found {}",
                          root.IsNull() ? "an empty document" : Reader::type_name(root)));
      return true;
    }
    std::vector<std::string> allowed = {"fml",       "system",  "description", "modes",
                                        "variables", "include", "components",  "connections",
                                        "functions", "impacts", "refinements", "recoveries"};
    bool has_modes = false, has_system = false;
    std::vector<std::pair<std::filesystem::path, core::SourceLocation>> includes;
    r.for_each_key(
        root, is_root ? "model" : "included file", allowed,
        [&](const std::string& key, const YAML::Node& value, const core::SourceLocation& key_at) {
          try {
            top_key(r, key, value, key_at, is_root, file_name, model, includes, has_modes,
                    has_system);
          } catch (const YAML::Exception& e) {
            // Defensive: every access above checks types first.
            r.error(r.at(value), std::string("unexpected YAML structure: ") + e.what());
          }
        });
    if (is_root) {
      if (!has_system) r.error(r.at(root), "model: missing key 'system'");
      if (!has_modes) r.error(r.at(root), "model: missing key 'modes'");
    }
    for (const auto& [path, where] : includes) {
      if (!include(path, where, model)) return false;
    }
    return true;
  }

  core::Diagnostics syntax_;

 private:
  void top_key(Reader& r, const std::string& key, const YAML::Node& value,
               const core::SourceLocation& key_at, bool is_root, const std::string& file_name,
               ModelDecl& model,
               std::vector<std::pair<std::filesystem::path, core::SourceLocation>>& includes,
               bool& has_modes, bool& has_system) {
    if (!is_root && (key == "system" || key == "modes")) {
      r.error(key_at, fmt::format("'{}' may only be given in the root file", key));
      return;
    }
    if (key == "fml") {
      auto v = r.finite_number(value, "fml version");
      if (v && *v != 1) {
        r.error(r.at(value),
                fmt::format("unsupported FML version {} (this haven reads version 1)", *v));
      }
    } else if (key == "system") {
      has_system = true;
      if (auto id = r.identifier(value, "system")) model.system = *id;
    } else if (key == "description") {
      r.text(value, "description");
    } else if (key == "modes") {
      has_modes = true;
      model.modes = r.identifiers(value, "modes");
      if (value.IsSequence() && value.size() == 0)
        r.error(r.at(value), "modes: expected at least one mode (the first is the initial mode)");
    } else if (key == "variables") {
      r.variables(value, model.variables);
    } else if (key == "include") {
      r.for_each_item(value, "include", [&](const YAML::Node& item, std::size_t) {
        auto s = r.scalar(item, "include");
        if (!s) return;
        if (s->empty()) {
          r.error(r.at(item), "include: expected a file path");
          return;
        }
        std::filesystem::path p(*s);
        if (p.is_relative()) p = std::filesystem::path(file_name).parent_path() / p;
        includes.emplace_back(p.lexically_normal(), r.at(item));
      });
    } else if (key == "components") {
      r.for_each_item(value, "components", [&](const YAML::Node& item, std::size_t) {
        r.component(item, model.components, 1);
      });
    } else if (key == "connections") {
      r.for_each_item(value, "connections", [&](const YAML::Node& item, std::size_t) {
        if (auto c = r.connection(item, "connection")) model.connections.push_back(std::move(*c));
      });
    } else if (key == "functions") {
      r.for_each_item(value, "functions", [&](const YAML::Node& item, std::size_t) {
        r.function(item, model.functions);
      });
    } else if (key == "impacts") {
      r.for_each_item(value, "impacts",
                      [&](const YAML::Node& item, std::size_t) { r.impact(item, model.impacts); });
    } else if (key == "refinements") {
      r.for_each_item(value, "refinements", [&](const YAML::Node& item, std::size_t) {
        r.refinement(item, model.refinements);
      });
    } else if (key == "recoveries") {
      r.for_each_item(value, "recoveries", [&](const YAML::Node& item, std::size_t) {
        r.recovery(item, model.recoveries);
      });
    }
  }

  bool include(const std::filesystem::path& path, const core::SourceLocation& where,
               ModelDecl& model) {
    const std::string name = path.string();
    if (std::find(stack_.begin(), stack_.end(), name) != stack_.end()) {
      std::string cycle;
      for (auto it = std::find(stack_.begin(), stack_.end(), name); it != stack_.end(); ++it)
        cycle += *it + " → ";
      cycle += name;
      diagnostics_.error(where, "include cycle: " + cycle);
      return true;
    }
    if (std::find(model.files.begin(), model.files.end(), name) != model.files.end()) {
      diagnostics_.warning(where, fmt::format("'{}' is already included; ignored", name));
      return true;
    }
    if (!read_include_) {
      diagnostics_.error(where,
                         fmt::format("cannot include '{}': includes are not allowed here", name));
      return true;
    }
    auto text = read_include_(path);
    if (!text) {
      diagnostics_.error(where, fmt::format("cannot include '{}': {}", name, text.error().message));
      return true;
    }
    stack_.push_back(name);
    const bool ok = load(*text, name, false, model);
    stack_.pop_back();
    return ok;
  }

 public:
  std::vector<std::string> stack_;

 private:
  core::Diagnostics& diagnostics_;
  const IncludeReader& read_include_;
  std::size_t budget_ = 1;  // grows with each file read
};

}  // namespace

core::Result<ModelDecl> parse_model(std::string_view text, const std::string& file_name,
                                    core::Diagnostics& diagnostics,
                                    const IncludeReader& read_include) {
  ModelDecl model;
  Loader loader(diagnostics, read_include);
  loader.stack_.push_back(std::filesystem::path(file_name).lexically_normal().string());
  if (!loader.load(text, file_name, true, model)) {
    return core::fail(
        core::ErrorKind::parse,
        fmt::format("{}: not a readable FML file", loader.syntax_.items().front().location.file),
        loader.syntax_);
  }
  return model;
}

}  // namespace haven::fml
