#include "haven/fml/compiled_json.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/json.hpp"

namespace haven::fml {

namespace {

using Json = nlohmann::json;

Json index_or_null(std::size_t i) { return i == kNone ? Json(nullptr) : Json(i); }
Json number_or_null(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

Json range_json(const Range& r) {
  Json j = Json::object();
  if (r.min) j["min"] = *r.min;
  if (r.max) j["max"] = *r.max;
  return j;
}

Json ranges_json(const std::map<std::string, Range>& ranges) {
  Json j = Json::object();
  for (const auto& [k, r] : ranges) j[k] = range_json(r);
  return j;
}

Json requirements_json(const Requirements& r) {
  Json j = {{"modes", r.modes}, {"variables", ranges_json(r.variables)}};
  j["at_waypoint_tag"] = r.at_waypoint_tag ? Json(*r.at_waypoint_tag) : Json(nullptr);
  return j;
}

}  // namespace

std::string to_json(const CompiledModel& m) {
  Json j;
  j["format"] = kCompiledFormatTag;
  j["schema_version"] = m.schema_version;
  j["system"] = m.system;
  j["modes"] = m.modes;
  j["variables"] = Json::array();
  for (const auto& v : m.variables)
    j["variables"].push_back({{"id", v.id},
                              {"unit", v.unit},
                              {"min", number_or_null(v.min)},
                              {"max", number_or_null(v.max)}});
  j["components"] = Json::array();
  for (const auto& c : m.components)
    j["components"].push_back({{"id", c.id}, {"parent", index_or_null(c.parent)}});
  j["faults"] = Json::array();
  for (const auto& f : m.faults)
    j["faults"].push_back({{"id", f.id},
                           {"component", index_or_null(f.component)},
                           {"prior", f.prior ? Json(*f.prior) : Json(nullptr)}});
  j["tests"] = Json::array();
  for (const auto& t : m.tests)
    j["tests"].push_back({{"id", t.id},
                          {"component", index_or_null(t.component)},
                          {"active", t.active},
                          {"latching", t.latching}});
  j["functions"] = Json::array();
  for (const auto& f : m.functions)
    j["functions"].push_back({{"id", f.id},
                              {"gate", f.gate == Gate::all ? "all" : "any"},
                              {"children", f.children},
                              {"implemented_by", f.implemented_by},
                              {"parent", index_or_null(f.parent)}});
  j["matrices"] = Json::array();
  for (const auto& mm : m.matrices) {
    Json mj;
    mj["mode"] = mm.mode;
    mj["observable"] = Json::array();
    for (bool b : mm.observable) mj["observable"].push_back(b);
    mj["cover"] = Json::array();
    for (const auto& c : mm.cover) mj["cover"].push_back(c.indices());
    mj["windows"] = Json::array();
    for (const auto& w : mm.windows)
      mj["windows"].push_back(
          Json::array({w.test, w.fault, w.earliest_s, number_or_null(w.latest_s)}));
    j["matrices"].push_back(std::move(mj));
  }
  j["fault_functions"] = Json::array();
  for (const auto& ff : m.fault_functions)
    j["fault_functions"].push_back({{"lost", ff.lost}, {"degraded", ff.degraded}});
  j["impacts"] = Json::array();
  for (const auto& i : m.impacts) {
    Json ij = {{"faults", i.faults},
               {"lost", i.lost},
               {"degraded", i.degraded},
               {"restrict", ranges_json(i.restrict)}};
    ij["force_mode"] = i.force_mode ? Json(*i.force_mode) : Json(nullptr);
    j["impacts"].push_back(std::move(ij));
  }
  j["refinements"] = Json::array();
  for (const auto& r : m.refinements) {
    Json rj = {{"group", r.group}, {"procedures", Json::array()}};
    for (const auto& p : r.procedures)
      rj["procedures"].push_back(
          {{"id", p.id},
           {"maneuver", {{"climb_m", p.maneuver.climb_m}, {"hold_s", p.maneuver.hold_s}}},
           {"duration_s", p.duration_s},
           {"enables", p.enables},
           {"requires", requirements_json(p.conditions)},
           {"cost", p.cost},
           {"max_uses", p.max_uses}});
    j["refinements"].push_back(std::move(rj));
  }
  j["recoveries"] = Json::array();
  for (const auto& r : m.recoveries) {
    Json rj = {{"id", r.id},
               {"trigger", r.trigger},
               {"requires", requirements_json(r.conditions)},
               {"restores", r.restores},
               {"restrict", ranges_json(r.restrict)},
               {"once", r.once}};
    rj["result_mode"] = r.result_mode ? Json(*r.result_mode) : Json(nullptr);
    j["recoveries"].push_back(std::move(rj));
  }
  return j.dump() + "\n";
}

namespace {

// Thrown inside the reader only; caught in compiled_model_from_json.
struct Bad {
  std::string where;
  std::string what;
};

class JsonReader {
 public:
  const Json& member(const Json& j, const char* key, const std::string& at) {
    if (!j.is_object()) throw Bad{at, "expected an object"};
    auto it = j.find(key);
    if (it == j.end()) throw Bad{at, fmt::format("missing member '{}'", key)};
    return *it;
  }
  const Json& array(const Json& j, const char* key, const std::string& at) {
    const Json& a = member(j, key, at);
    if (!a.is_array()) throw Bad{at + "/" + key, "expected an array"};
    return a;
  }
  std::string string(const Json& j, const char* key, const std::string& at) {
    const Json& s = member(j, key, at);
    if (!s.is_string()) throw Bad{at + "/" + key, "expected a string"};
    return s.get<std::string>();
  }
  bool boolean(const Json& j, const char* key, const std::string& at) {
    const Json& b = member(j, key, at);
    if (!b.is_boolean()) throw Bad{at + "/" + key, "expected true or false"};
    return b.get<bool>();
  }
  double number(const Json& j, const std::string& at) {
    if (!j.is_number()) throw Bad{at, "expected a number"};
    const double x = j.get<double>();
    if (!std::isfinite(x)) throw Bad{at, "expected a finite number"};
    return x;
  }
  double number(const Json& j, const char* key, const std::string& at) {
    return number(member(j, key, at), at + "/" + key);
  }
  std::optional<double> optional_number(const Json& j, const char* key, const std::string& at) {
    const Json& x = member(j, key, at);
    if (x.is_null()) return std::nullopt;
    return number(x, at + "/" + key);
  }
  std::size_t index(const Json& j, std::size_t limit, const std::string& at) {
    if (!j.is_number_unsigned()) throw Bad{at, "expected an index (a whole number ≥ 0)"};
    const auto i = j.get<std::uint64_t>();
    if (i >= limit) throw Bad{at, fmt::format("index {} out of range (size {})", i, limit)};
    return static_cast<std::size_t>(i);
  }
  std::size_t optional_index(const Json& j, const char* key, std::size_t limit,
                             const std::string& at) {
    const Json& x = member(j, key, at);
    if (x.is_null()) return kNone;
    return index(x, limit, at + "/" + key);
  }
  std::vector<std::size_t> indices(const Json& j, const char* key, std::size_t limit,
                                   const std::string& at) {
    const Json& a = array(j, key, at);
    std::vector<std::size_t> out;
    out.reserve(a.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      out.push_back(index(a[i], limit, fmt::format("{}/{}/{}", at, key, i)));
    return out;
  }
  std::map<std::string, Range> ranges(const Json& j, const char* key, const std::string& at) {
    const Json& o = member(j, key, at);
    if (!o.is_object()) throw Bad{at + "/" + key, "expected an object"};
    std::map<std::string, Range> out;
    for (auto it = o.begin(); it != o.end(); ++it) {
      const std::string p = at + "/" + key + "/" + it.key();
      if (!it->is_object()) throw Bad{p, "expected an object with min and/or max"};
      Range r;
      if (it->contains("min")) r.min = number((*it)["min"], p + "/min");
      if (it->contains("max")) r.max = number((*it)["max"], p + "/max");
      out[it.key()] = r;
    }
    return out;
  }
  Requirements requirements(const Json& j, const char* key, std::size_t modes,
                            const std::string& at) {
    const Json& r = member(j, key, at);
    const std::string p = at + "/" + key;
    Requirements out;
    out.modes = indices(r, "modes", modes, p);
    out.variables = ranges(r, "variables", p);
    const Json& tag = member(r, "at_waypoint_tag", p);
    if (tag.is_string()) {
      out.at_waypoint_tag = tag.get<std::string>();
    } else if (!tag.is_null()) {
      throw Bad{p + "/at_waypoint_tag", "expected a string or null"};
    }
    return out;
  }
};

CompiledModel read(const Json& j) {
  JsonReader r;
  CompiledModel m;
  if (!j.is_object()) throw Bad{"", "expected a JSON object"};
  if (!j.contains("format") || j["format"] != kCompiledFormatTag)
    throw Bad{"/format", fmt::format("not a compiled FML model (expected \"format\": \"{}\")",
                                     kCompiledFormatTag)};
  const Json& version = r.member(j, "schema_version", "");
  if (!version.is_number_integer() || version.get<std::int64_t>() != kCompiledSchemaVersion)
    throw Bad{"/schema_version", fmt::format("unsupported schema version {} (this haven reads {})",
                                             version.dump(), kCompiledSchemaVersion)};
  m.schema_version = kCompiledSchemaVersion;
  m.system = r.string(j, "system", "");
  for (const auto& mode : r.array(j, "modes", "")) {
    if (!mode.is_string()) throw Bad{"/modes", "expected strings"};
    m.modes.push_back(mode.get<std::string>());
  }
  if (m.modes.empty()) throw Bad{"/modes", "expected at least one mode"};
  const Json& vars = r.array(j, "variables", "");
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const std::string p = fmt::format("/variables/{}", i);
    Variable v;
    v.id = r.string(vars[i], "id", p);
    v.unit = r.string(vars[i], "unit", p);
    v.min = r.optional_number(vars[i], "min", p).value_or(-std::numeric_limits<double>::infinity());
    v.max = r.optional_number(vars[i], "max", p).value_or(std::numeric_limits<double>::infinity());
    m.variables.push_back(std::move(v));
  }
  const Json& comps = r.array(j, "components", "");
  for (std::size_t i = 0; i < comps.size(); ++i) {
    const std::string p = fmt::format("/components/{}", i);
    // A parent precedes its children (pre-order), which also rules out cycles.
    m.components.push_back(
        {r.string(comps[i], "id", p), r.optional_index(comps[i], "parent", i, p)});
  }
  const std::size_t nc = m.components.size();
  const Json& faults = r.array(j, "faults", "");
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const std::string p = fmt::format("/faults/{}", i);
    FaultInfo f;
    f.id = r.string(faults[i], "id", p);
    f.component = r.optional_index(faults[i], "component", nc, p);
    f.prior = r.optional_number(faults[i], "prior", p);
    if (f.prior && (*f.prior < 0 || *f.prior > 1))
      throw Bad{p + "/prior", "expected a probability"};
    m.faults.push_back(std::move(f));
  }
  const std::size_t nf = m.faults.size();
  const Json& tests = r.array(j, "tests", "");
  for (std::size_t i = 0; i < tests.size(); ++i) {
    const std::string p = fmt::format("/tests/{}", i);
    m.tests.push_back({r.string(tests[i], "id", p), r.optional_index(tests[i], "component", nc, p),
                       r.boolean(tests[i], "active", p), r.boolean(tests[i], "latching", p)});
  }
  const std::size_t nt = m.tests.size();
  const Json& funcs = r.array(j, "functions", "");
  for (std::size_t i = 0; i < funcs.size(); ++i) {
    const std::string p = fmt::format("/functions/{}", i);
    FunctionInfo f;
    f.id = r.string(funcs[i], "id", p);
    const std::string gate = r.string(funcs[i], "gate", p);
    if (gate != "all" && gate != "any") throw Bad{p + "/gate", "expected \"all\" or \"any\""};
    f.gate = gate == "all" ? Gate::all : Gate::any;
    f.children = r.indices(funcs[i], "children", funcs.size(), p);
    f.implemented_by = r.indices(funcs[i], "implemented_by", nc, p);
    f.parent = r.optional_index(funcs[i], "parent", funcs.size(), p);
    m.functions.push_back(std::move(f));
  }
  // The function tree must be a tree: each child names its parent back, no cycles.
  for (std::size_t i = 0; i < m.functions.size(); ++i) {
    for (std::size_t c : m.functions[i].children)
      if (m.functions[c].parent != i)
        throw Bad{fmt::format("/functions/{}/children", i), "child does not name this parent"};
    std::size_t steps = 0;
    for (std::size_t p = m.functions[i].parent; p != kNone; p = m.functions[p].parent)
      if (++steps > m.functions.size()) throw Bad{fmt::format("/functions/{}", i), "cycle"};
  }
  const Json& matrices = r.array(j, "matrices", "");
  if (matrices.size() != m.modes.size())
    throw Bad{"/matrices", fmt::format("expected one matrix per mode ({})", m.modes.size())};
  for (std::size_t k = 0; k < matrices.size(); ++k) {
    const std::string p = fmt::format("/matrices/{}", k);
    ModeMatrix mm;
    mm.mode = r.string(matrices[k], "mode", p);
    if (mm.mode != m.modes[k]) throw Bad{p + "/mode", "matrices must follow the order of modes"};
    const Json& obs = r.array(matrices[k], "observable", p);
    const Json& cover = r.array(matrices[k], "cover", p);
    if (obs.size() != nt || cover.size() != nt)
      throw Bad{p, fmt::format("expected {} entries in observable and cover (one per test)", nt)};
    for (std::size_t t = 0; t < nt; ++t) {
      if (!obs[t].is_boolean())
        throw Bad{fmt::format("{}/observable/{}", p, t), "expected a boolean"};
      mm.observable.push_back(obs[t].get<bool>());
      core::Bitset b(nf);
      if (!cover[t].is_array()) throw Bad{fmt::format("{}/cover/{}", p, t), "expected an array"};
      for (std::size_t i = 0; i < cover[t].size(); ++i)
        b.set(r.index(cover[t][i], nf, fmt::format("{}/cover/{}/{}", p, t, i)));
      mm.cover.push_back(std::move(b));
    }
    const Json& windows = r.array(matrices[k], "windows", p);
    for (std::size_t i = 0; i < windows.size(); ++i) {
      const std::string wp = fmt::format("{}/windows/{}", p, i);
      const Json& w = windows[i];
      if (!w.is_array() || w.size() != 4)
        throw Bad{wp, "expected [test, fault, earliest_s, latest_s]"};
      AlarmWindow aw;
      aw.test = r.index(w[0], nt, wp + "/0");
      aw.fault = r.index(w[1], nf, wp + "/1");
      aw.earliest_s = r.number(w[2], wp + "/2");
      aw.latest_s =
          w[3].is_null() ? std::numeric_limits<double>::infinity() : r.number(w[3], wp + "/3");
      if (aw.latest_s < aw.earliest_s) throw Bad{wp, "latest_s below earliest_s"};
      mm.windows.push_back(aw);
    }
    m.matrices.push_back(std::move(mm));
  }
  const Json& ff = r.array(j, "fault_functions", "");
  if (ff.size() != nf) throw Bad{"/fault_functions", "expected one entry per fault"};
  for (std::size_t i = 0; i < nf; ++i) {
    const std::string p = fmt::format("/fault_functions/{}", i);
    m.fault_functions.push_back({r.indices(ff[i], "lost", m.functions.size(), p),
                                 r.indices(ff[i], "degraded", m.functions.size(), p)});
  }
  const Json& impacts = r.array(j, "impacts", "");
  for (std::size_t i = 0; i < impacts.size(); ++i) {
    const std::string p = fmt::format("/impacts/{}", i);
    Impact im;
    im.faults = r.indices(impacts[i], "faults", nf, p);
    im.lost = r.indices(impacts[i], "lost", m.functions.size(), p);
    im.degraded = r.indices(impacts[i], "degraded", m.functions.size(), p);
    im.restrict = r.ranges(impacts[i], "restrict", p);
    const std::size_t fm = r.optional_index(impacts[i], "force_mode", m.modes.size(), p);
    if (fm != kNone) im.force_mode = fm;
    m.impacts.push_back(std::move(im));
  }
  const Json& refinements = r.array(j, "refinements", "");
  for (std::size_t i = 0; i < refinements.size(); ++i) {
    const std::string p = fmt::format("/refinements/{}", i);
    Refinement rf;
    rf.group = r.indices(refinements[i], "group", nf, p);
    const Json& procs = r.array(refinements[i], "procedures", p);
    for (std::size_t k = 0; k < procs.size(); ++k) {
      const std::string pp = fmt::format("{}/procedures/{}", p, k);
      Procedure pr;
      pr.id = r.string(procs[k], "id", pp);
      const Json& man = r.member(procs[k], "maneuver", pp);
      pr.maneuver.climb_m = r.number(man, "climb_m", pp + "/maneuver");
      pr.maneuver.hold_s = r.number(man, "hold_s", pp + "/maneuver");
      pr.duration_s = r.number(procs[k], "duration_s", pp);
      pr.enables = r.indices(procs[k], "enables", nt, pp);
      pr.conditions = r.requirements(procs[k], "requires", m.modes.size(), pp);
      pr.cost = r.number(procs[k], "cost", pp);
      const Json& uses = r.member(procs[k], "max_uses", pp);
      if (!uses.is_number_unsigned() || uses.get<std::uint64_t>() > 0xffffffffULL)
        throw Bad{pp + "/max_uses", "expected a whole number ≥ 0"};
      pr.max_uses = static_cast<std::uint32_t>(uses.get<std::uint64_t>());
      rf.procedures.push_back(std::move(pr));
    }
    m.refinements.push_back(std::move(rf));
  }
  const Json& recoveries = r.array(j, "recoveries", "");
  for (std::size_t i = 0; i < recoveries.size(); ++i) {
    const std::string p = fmt::format("/recoveries/{}", i);
    Recovery rc;
    rc.id = r.string(recoveries[i], "id", p);
    rc.trigger = r.indices(recoveries[i], "trigger", nf, p);
    rc.conditions = r.requirements(recoveries[i], "requires", m.modes.size(), p);
    const std::size_t rm = r.optional_index(recoveries[i], "result_mode", m.modes.size(), p);
    if (rm != kNone) rc.result_mode = rm;
    rc.restores = r.indices(recoveries[i], "restores", m.functions.size(), p);
    rc.restrict = r.ranges(recoveries[i], "restrict", p);
    rc.once = r.boolean(recoveries[i], "once", p);
    m.recoveries.push_back(std::move(rc));
  }
  return m;
}

}  // namespace

bool looks_like_compiled_json(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos || text[first] != '{') return false;
  const Json j = Json::parse(text.begin(), text.end(), nullptr, false);
  return j.is_object() && j.contains("format") && j["format"] == kCompiledFormatTag;
}

core::Result<CompiledModel> compiled_model_from_json(std::string_view text,
                                                     const std::string& file_name) {
  auto parsed = core::parse_json_document(text, file_name);
  if (!parsed) return std::unexpected(parsed.error());
  const Json j = std::move(*parsed);
  try {
    return read(j);
  } catch (const Bad& bad) {
    return core::fail(core::ErrorKind::parse,
                      fmt::format("{}: not a valid compiled model: at {}: {}", file_name,
                                  bad.where.empty() ? "/" : bad.where, bad.what));
  } catch (const Json::exception& e) {
    return core::fail(core::ErrorKind::parse,
                      fmt::format("{}: not a valid compiled model: {}", file_name, e.what()));
  }
}

}  // namespace haven::fml
