#include "haven/diagnosis/json.hpp"

#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/json.hpp"

namespace haven::diagnosis {

namespace {

using Json = nlohmann::ordered_json;

std::string procedure_id(const fml::CompiledModel& model, const ProcedureRef& ref) {
  return model.refinements[ref.refinement].procedures[ref.procedure].id;
}

Json fault_ids(const fml::CompiledModel& model, const std::vector<std::size_t>& faults) {
  Json out = Json::array();
  for (std::size_t f : faults) out.push_back(model.faults[f].id);
  return out;
}

Json procedure_json(const fml::CompiledModel& model, const RankedProcedure& p) {
  Json out;
  out["id"] = procedure_id(model, p.procedure);
  out["refinement"] = p.procedure.refinement;
  out["score"] = p.score;
  out["information_gain_bits"] = p.information_gain_bits;
  out["cost"] = p.cost;
  out["predicted_mode"] = model.modes[p.predicted_mode];
  Json outcomes = Json::array();
  for (const auto& o : p.outcomes) outcomes.push_back(fault_ids(model, o));
  out["outcomes"] = std::move(outcomes);
  return out;
}

// Reading: a failure is a std::runtime_error with a message, caught at the boundary.
[[noreturn]] void bad(const std::string& message) { throw std::runtime_error(message); }

const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object()) bad(fmt::format("{}: expected an object", where));
  const auto it = j.find(key);
  if (it == j.end()) bad(fmt::format("{}: missing \"{}\"", where, key));
  return *it;
}

const nlohmann::json& list(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json& v = field(j, key, where);
  if (!v.is_array()) bad(fmt::format("{}: \"{}\" must be a list", where, key));
  return v;
}

template <typename T>
T value_of(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json& v = field(j, key, where);
  try {
    return v.get<T>();
  } catch (const nlohmann::json::exception&) {
    bad(fmt::format("{}: \"{}\" has the wrong type", where, key));
  }
}

class IdIndex {
 public:
  IdIndex(const fml::CompiledModel& model) {
    for (std::size_t i = 0; i < model.faults.size(); ++i) faults_[model.faults[i].id] = i;
    for (std::size_t i = 0; i < model.tests.size(); ++i) tests_[model.tests[i].id] = i;
    for (std::size_t i = 0; i < model.components.size(); ++i)
      components_[model.components[i].id] = i;
    for (std::size_t i = 0; i < model.modes.size(); ++i) modes_[model.modes[i]] = i;
    for (std::size_t r = 0; r < model.refinements.size(); ++r)
      for (std::size_t p = 0; p < model.refinements[r].procedures.size(); ++p)
        procedures_[{r, model.refinements[r].procedures[p].id}] = p;
  }
  std::size_t fault(const std::string& id) const { return find(faults_, id, "fault"); }
  std::size_t test(const std::string& id) const { return find(tests_, id, "test"); }
  std::size_t component(const std::string& id) const { return find(components_, id, "component"); }
  std::size_t mode(const std::string& id) const { return find(modes_, id, "mode"); }
  ProcedureRef procedure(std::size_t refinement, const std::string& id) const {
    const auto it = procedures_.find({refinement, id});
    if (it == procedures_.end())
      bad(fmt::format("refinement #{} has no procedure '{}'", refinement, id));
    return {refinement, it->second};
  }

 private:
  static std::size_t find(const std::map<std::string, std::size_t>& m, const std::string& id,
                          const char* what) {
    const auto it = m.find(id);
    if (it == m.end()) bad(fmt::format("unknown {} '{}'", what, id));
    return it->second;
  }
  std::map<std::string, std::size_t> faults_, tests_, components_, modes_;
  std::map<std::pair<std::size_t, std::string>, std::size_t> procedures_;
};

std::vector<std::size_t> read_fault_list(const nlohmann::json& j, const IdIndex& ids,
                                         const std::string& where) {
  if (!j.is_array()) bad(fmt::format("{}: expected a list of fault ids", where));
  std::vector<std::size_t> out;
  for (const auto& e : j) {
    if (!e.is_string()) bad(fmt::format("{}: expected a list of fault ids", where));
    out.push_back(ids.fault(e.get<std::string>()));
  }
  return out;
}

Label read_label(const std::string& s) {
  for (Label l : {Label::good, Label::bad, Label::suspect, Label::unknown})
    if (to_string(l) == s) return l;
  bad(fmt::format("'{}' is not a label", s));
}

}  // namespace

std::optional<Recommendation> recommended_procedure(const Diagnosis& diagnosis) {
  std::optional<Recommendation> best;
  for (std::size_t g = 0; g < diagnosis.groups.size(); ++g) {
    const auto& procs = diagnosis.groups[g].procedures;
    if (procs.empty()) continue;
    if (!best || procs.front().score > best->procedure.score)
      best = Recommendation{g, procs.front()};
  }
  return best;
}

std::string to_json(const Diagnosis& d, const fml::CompiledModel& model) {
  Json j;
  j["format"] = kDiagnosisFormatTag;
  j["version"] = kDiagnosisFormatVersion;
  j["system"] = model.system;
  j["mode"] = model.modes[d.mode];
  j["t_s"] = d.t_s;
  Json active = Json::array();
  for (const auto& ref : d.active_procedures)
    active.push_back({{"id", procedure_id(model, ref)}, {"refinement", ref.refinement}});
  j["active_procedures"] = std::move(active);

  Json tests = Json::array();
  for (std::size_t t = 0; t < d.effective_results.size(); ++t)
    tests.push_back({{"id", model.tests[t].id}, {"result", to_string(d.effective_results[t])}});
  j["tests"] = std::move(tests);

  Json faults = Json::array();
  for (std::size_t f = 0; f < d.faults.size(); ++f) {
    const FaultHealth& h = d.faults[f];
    Json e;
    e["id"] = model.faults[f].id;
    const std::size_t c = model.faults[f].component;
    e["component"] = c == fml::kNone ? Json(nullptr) : Json(model.components[c].id);
    e["label"] = to_string(h.label);
    e["single_fault_candidate"] = h.single_fault_candidate;
    e["in_minimal_diagnosis"] = h.in_minimal_diagnosis;
    e["redundant"] = h.redundant;
    faults.push_back(std::move(e));
  }
  j["faults"] = std::move(faults);

  Json components = Json::array();
  for (std::size_t c = 0; c < d.components.size(); ++c)
    components.push_back({{"id", model.components[c].id}, {"label", to_string(d.components[c])}});
  j["components"] = std::move(components);

  Json groups = Json::array();
  for (const AmbiguityGroup& g : d.groups) {
    Json e;
    e["faults"] = fault_ids(model, g.faults);
    e["entropy_bits"] = g.entropy_bits;
    Json procs = Json::array();
    for (const auto& p : g.procedures) procs.push_back(procedure_json(model, p));
    e["procedures"] = std::move(procs);
    groups.push_back(std::move(e));
  }
  j["groups"] = std::move(groups);

  Json diagnoses;
  diagnoses["status"] = to_string(d.diagnoses_status);
  diagnoses["max_cardinality"] = d.limits.max_cardinality;
  diagnoses["max_diagnoses"] = d.limits.max_diagnoses;
  diagnoses["node_budget"] = d.limits.node_budget;
  diagnoses["nodes"] = d.diagnosis_nodes;
  Json items = Json::array();
  for (const MinimalDiagnosis& m : d.diagnoses)
    items.push_back({{"faults", fault_ids(model, m.faults)},
                     {"log_prior_odds", m.log_prior_odds},
                     {"probability", m.probability}});
  diagnoses["items"] = std::move(items);
  j["diagnoses"] = std::move(diagnoses);

  Json inconsistent = Json::array();
  for (std::size_t t : d.inconsistent_tests) inconsistent.push_back(model.tests[t].id);
  j["inconsistent_tests"] = std::move(inconsistent);

  if (const auto rec = recommended_procedure(d)) {
    Json r = procedure_json(model, rec->procedure);
    r["group"] = rec->group;
    j["recommended_procedure"] = std::move(r);
  } else {
    j["recommended_procedure"] = nullptr;
  }
  return j.dump(2) + "\n";
}

core::Result<Diagnosis> diagnosis_from_json(std::string_view text, const fml::CompiledModel& model,
                                            const std::string& file_name) {
  auto parsed = core::parse_json_document(text, file_name);
  if (!parsed) return std::unexpected(parsed.error());
  const nlohmann::json j = std::move(*parsed);
  try {
    const IdIndex ids(model);
    if (value_of<std::string>(j, "format", "document") != kDiagnosisFormatTag)
      bad(fmt::format("not a diagnosis document (\"format\" is not \"{}\")", kDiagnosisFormatTag));
    if (value_of<int>(j, "version", "document") != kDiagnosisFormatVersion)
      bad(fmt::format("unsupported version (this reader knows {})", kDiagnosisFormatVersion));
    Diagnosis d;
    d.mode = ids.mode(value_of<std::string>(j, "mode", "document"));
    d.t_s = value_of<double>(j, "t_s", "document");
    for (const auto& a : list(j, "active_procedures", "document"))
      d.active_procedures.push_back(
          ids.procedure(value_of<std::size_t>(a, "refinement", "procedure"),
                        value_of<std::string>(a, "id", "procedure")));
    d.effective_results.assign(model.tests.size(), TestResult::unknown);
    for (const auto& t : list(j, "tests", "document")) {
      const auto r = parse_test_result(value_of<std::string>(t, "result", "test"));
      if (!r) bad("a test result is not PASS, FAIL or UNKNOWN");
      d.effective_results[ids.test(value_of<std::string>(t, "id", "test"))] = *r;
    }
    d.faults.assign(model.faults.size(), FaultHealth{});
    for (const auto& f : list(j, "faults", "document")) {
      FaultHealth& h = d.faults[ids.fault(value_of<std::string>(f, "id", "fault"))];
      h.label = read_label(value_of<std::string>(f, "label", "fault"));
      h.single_fault_candidate = value_of<bool>(f, "single_fault_candidate", "fault");
      h.in_minimal_diagnosis = value_of<bool>(f, "in_minimal_diagnosis", "fault");
      h.redundant = value_of<bool>(f, "redundant", "fault");
    }
    d.components.assign(model.components.size(), Label::unknown);
    for (const auto& c : list(j, "components", "document"))
      d.components[ids.component(value_of<std::string>(c, "id", "component"))] =
          read_label(value_of<std::string>(c, "label", "component"));
    for (const auto& g : list(j, "groups", "document")) {
      AmbiguityGroup group;
      group.faults = read_fault_list(field(g, "faults", "group"), ids, "group");
      group.entropy_bits = value_of<double>(g, "entropy_bits", "group");
      for (const auto& p : list(g, "procedures", "group")) {
        RankedProcedure rp;
        rp.procedure = ids.procedure(value_of<std::size_t>(p, "refinement", "procedure"),
                                     value_of<std::string>(p, "id", "procedure"));
        rp.score = value_of<double>(p, "score", "procedure");
        rp.information_gain_bits = value_of<double>(p, "information_gain_bits", "procedure");
        rp.cost = value_of<double>(p, "cost", "procedure");
        rp.predicted_mode = ids.mode(value_of<std::string>(p, "predicted_mode", "procedure"));
        for (const auto& o : list(p, "outcomes", "procedure"))
          rp.outcomes.push_back(read_fault_list(o, ids, "outcome"));
        group.procedures.push_back(std::move(rp));
      }
      d.groups.push_back(std::move(group));
    }
    const auto& diagnoses = field(j, "diagnoses", "document");
    const std::string status = value_of<std::string>(diagnoses, "status", "diagnoses");
    if (status == "complete")
      d.diagnoses_status = EnumerationStatus::complete;
    else if (status == "budget_exhausted")
      d.diagnoses_status = EnumerationStatus::budget_exhausted;
    else
      bad(fmt::format("'{}' is not an enumeration status", status));
    d.limits.max_cardinality = value_of<std::size_t>(diagnoses, "max_cardinality", "diagnoses");
    d.limits.max_diagnoses = value_of<std::size_t>(diagnoses, "max_diagnoses", "diagnoses");
    d.limits.node_budget = value_of<std::size_t>(diagnoses, "node_budget", "diagnoses");
    d.diagnosis_nodes = value_of<std::size_t>(diagnoses, "nodes", "diagnoses");
    for (const auto& m : list(diagnoses, "items", "diagnoses")) {
      MinimalDiagnosis md;
      md.faults = read_fault_list(field(m, "faults", "diagnosis"), ids, "diagnosis");
      md.log_prior_odds = value_of<double>(m, "log_prior_odds", "diagnosis");
      md.probability = value_of<double>(m, "probability", "diagnosis");
      d.diagnoses.push_back(std::move(md));
    }
    for (const auto& t : list(j, "inconsistent_tests", "document")) {
      if (!t.is_string()) bad("inconsistent_tests: expected test ids");
      d.inconsistent_tests.push_back(ids.test(t.get<std::string>()));
    }
    return d;
  } catch (const std::exception& e) {
    return core::fail(core::ErrorKind::parse, fmt::format("{}: {}", file_name, e.what()));
  }
}

}  // namespace haven::diagnosis
