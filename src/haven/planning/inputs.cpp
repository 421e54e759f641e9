#include "haven/planning/inputs.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/json.hpp"

namespace haven::planning {

namespace {

using nlohmann::json;

// Where a key first appears ("key":), else the start of the file. nlohmann keeps no positions;
// the first occurrence of a key is where a person looks for it.
core::SourceLocation key_location(std::string_view text, std::string_view file,
                                  std::string_view key) {
  const std::string needle = fmt::format("\"{}\"", key);
  auto pos = text.find(needle);
  return core::location_of_offset(text, file, pos == std::string_view::npos ? 0 : pos);
}

core::Result<json> parse_json(std::string_view text, std::string_view file) {
  return core::parse_json_document(text, file);
}

class Reader {
 public:
  Reader(std::string_view text, std::string_view file) : text_(text), file_(file) {}
  void error(std::string_view key, std::string message, std::string hint = {}) {
    diags_.error(key_location(text_, file_, key), std::move(message), std::move(hint));
  }
  std::optional<double> number(const json& obj, std::string_view key, bool required,
                               double min = -INFINITY, double max = INFINITY) {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) error(key, fmt::format("missing key '{}' (a number)", key));
      return std::nullopt;
    }
    if (!it->is_number()) {
      error(key, fmt::format("'{}' must be a number", key));
      return std::nullopt;
    }
    const double v = it->get<double>();
    if (!std::isfinite(v) || v < min || v > max) {
      error(key, fmt::format("'{}' = {} is outside [{}, {}]", key, v, min, max));
      return std::nullopt;
    }
    return v;
  }
  std::optional<std::string> string(const json& obj, std::string_view key) {
    auto it = obj.find(key);
    if (it == obj.end()) return std::nullopt;
    if (!it->is_string()) {
      error(key, fmt::format("'{}' must be a string", key));
      return std::nullopt;
    }
    return it->get<std::string>();
  }
  std::vector<std::string> strings(const json& obj, std::string_view key) {
    std::vector<std::string> out;
    auto it = obj.find(key);
    if (it == obj.end()) return out;
    if (!it->is_array()) {
      error(key, fmt::format("'{}' must be an array of strings", key));
      return out;
    }
    for (const auto& v : *it) {
      if (!v.is_string()) {
        error(key, fmt::format("'{}' must hold only strings", key));
        continue;
      }
      out.push_back(v.get<std::string>());
    }
    return out;
  }
  bool failed() const { return diags_.has_errors(); }
  core::Diagnostics& diags() { return diags_; }

 private:
  std::string_view text_;
  std::string_view file_;
  core::Diagnostics diags_;
};

std::optional<FaultLabel> parse_label(std::string label) {
  std::transform(label.begin(), label.end(), label.begin(),
                 [](unsigned char c) { return std::toupper(c); });
  if (label == "GOOD") return FaultLabel::good;
  if (label == "BAD") return FaultLabel::bad;
  if (label == "SUSPECT") return FaultLabel::suspect;
  if (label == "UNKNOWN") return FaultLabel::unknown;
  return std::nullopt;
}

}  // namespace

core::Result<StateFile> parse_state(std::string_view text, std::string_view file) {
  auto parsed = parse_json(text, file);
  if (!parsed) return std::unexpected(parsed.error());
  const json& j = *parsed;
  Reader r(text, file);
  StateFile s;
  if (!j.is_object()) {
    r.error("", "a STATE file is a JSON object");
    return core::fail(core::ErrorKind::parse, fmt::format("{}: invalid state", file), r.diags());
  }
  auto pos = j.find("position");
  if (pos == j.end() || !pos->is_object()) {
    r.error("position", "missing object 'position' {\"lat\": deg, \"lon\": deg}");
  } else {
    auto lat = r.number(*pos, "lat", true, -90, 90);
    auto lon = r.number(*pos, "lon", true, -180, 180);
    if (lat && lon) s.position = {*lat, *lon};
  }
  int alts = 0;
  for (auto [key, ref] : {std::pair{"alt_agl_m", core::AltitudeReference::agl},
                          std::pair{"alt_amsl_m", core::AltitudeReference::amsl},
                          std::pair{"alt_home_m", core::AltitudeReference::above_home}}) {
    if (j.contains(key)) {
      ++alts;
      if (auto v = r.number(j, key, true, -1000, 100000)) s.altitude = {*v, ref};
    }
  }
  if (alts != 1)
    r.error(alts ? "alt_" : "position",
            "give exactly one of 'alt_agl_m', 'alt_amsl_m', 'alt_home_m'");
  s.ground_speed_mps = r.number(j, "ground_speed_mps", false, 0, 200).value_or(0);
  s.t_s = r.number(j, "t_s", true).value_or(0);
  s.soc_fraction = r.number(j, "soc_fraction", true, 0, 1).value_or(0);
  s.soc_sigma = r.number(j, "soc_sigma", false, 0, 1).value_or(0);
  s.mode = r.string(j, "mode").value_or("");
  s.plan = r.string(j, "plan").value_or("");
  if (auto it = j.find("next_waypoint"); it != j.end()) {
    if (it->is_string()) {
      s.next_waypoint_name = it->get<std::string>();
    } else if (it->is_number_unsigned()) {
      s.next_waypoint_index = it->get<std::size_t>();
    } else {
      r.error("next_waypoint", "'next_waypoint' is a waypoint name or a 0-based index");
    }
  }
  s.tags_here = r.strings(j, "tags_here");
  s.recoveries_used = r.strings(j, "recoveries_used");
  if (auto it = j.find("procedures_flown"); it != j.end()) {
    if (!it->is_object()) {
      r.error("procedures_flown", "'procedures_flown' maps procedure ids to counts");
    } else {
      for (const auto& [k, v] : it->items()) {
        if (!v.is_number_unsigned()) {
          r.error(k, fmt::format("count of '{}' must be a non-negative integer", k));
          continue;
        }
        s.procedures_flown[k] = v.get<std::uint32_t>();
      }
    }
  }
  static const std::vector<std::string> kKnown = {"position",
                                                  "alt_agl_m",
                                                  "alt_amsl_m",
                                                  "alt_home_m",
                                                  "ground_speed_mps",
                                                  "t_s",
                                                  "soc_fraction",
                                                  "soc_sigma",
                                                  "mode",
                                                  "plan",
                                                  "next_waypoint",
                                                  "tags_here",
                                                  "recoveries_used",
                                                  "procedures_flown",
                                                  "comment"};
  for (const auto& [k, v] : j.items())
    if (std::find(kKnown.begin(), kKnown.end(), k) == kKnown.end())
      r.error(k, fmt::format("unknown key '{}'", k), core::did_you_mean(k, kKnown));
  if (r.failed())
    return core::fail(core::ErrorKind::parse, fmt::format("{}: invalid state", file), r.diags());
  return s;
}

core::Result<HealthFile> parse_health(std::string_view text, std::string_view file) {
  auto parsed = parse_json(text, file);
  if (!parsed) return std::unexpected(parsed.error());
  const json& j = *parsed;
  Reader r(text, file);
  HealthFile h;
  h.file = std::string(file);
  if (!j.is_object()) {
    r.error("", "a HEALTH file is a JSON object");
    return core::fail(core::ErrorKind::parse, fmt::format("{}: invalid health", file), r.diags());
  }
  // A `haven diagnose` document may hold the diagnosis under "diagnosis".
  const json& d = j.contains("diagnosis") && j["diagnosis"].is_object() ? j["diagnosis"] : j;
  auto label_of = [&](const json& v, std::string_view where) -> std::optional<FaultLabel> {
    if (!v.is_string()) {
      r.error(where, fmt::format("label of '{}' must be GOOD, BAD, SUSPECT or UNKNOWN", where));
      return std::nullopt;
    }
    auto l = parse_label(v.get<std::string>());
    if (!l)
      r.error(where, fmt::format("'{}' is not a label (GOOD, BAD, SUSPECT, UNKNOWN)",
                                 v.get<std::string>()));
    return l;
  };
  if (auto it = d.find("faults"); it != d.end()) {
    if (it->is_object()) {
      for (const auto& [id, v] : it->items())
        if (auto l = label_of(v, id)) h.labels[id] = *l;
    } else if (it->is_array()) {
      for (const auto& f : *it) {
        if (!f.is_object()) {
          r.error("faults", "each entry of 'faults' is an object {\"id\", \"label\"}");
          continue;
        }
        std::string id;
        for (const char* key : {"id", "fault"})
          if (f.contains(key) && f[key].is_string()) id = f[key].get<std::string>();
        if (id.empty()) {
          r.error("faults", "a fault entry without 'id'");
          continue;
        }
        if (!f.contains("label")) {
          r.error(id, fmt::format("fault '{}' has no 'label'", id));
          continue;
        }
        if (auto l = label_of(f["label"], id)) h.labels[id] = *l;
      }
    } else {
      r.error("faults", "'faults' maps fault ids to labels");
    }
  } else {
    r.error("faults", "missing 'faults' (fault id → GOOD/BAD/SUSPECT/UNKNOWN)");
  }
  if (auto it = d.find("groups"); it != d.end()) {
    if (!it->is_array()) {
      r.error("groups", "'groups' is an array of ambiguity groups");
    } else {
      for (const auto& g : *it) {
        HealthFile::Group group;
        const json* members = &g;
        if (g.is_object()) {
          if (!g.contains("faults")) {
            r.error("groups", "a group needs 'faults'");
            continue;
          }
          members = &g["faults"];
          if (auto p = g.find("procedures"); p != g.end() && p->is_array()) {
            for (const auto& proc : *p) {
              if (proc.is_string()) {
                group.procedures.push_back(proc.get<std::string>());
              } else if (proc.is_object()) {
                for (const char* key : {"id", "procedure"})
                  if (proc.contains(key) && proc[key].is_string()) {
                    group.procedures.push_back(proc[key].get<std::string>());
                    break;
                  }
              }
            }
          }
        }
        if (!members->is_array()) {
          r.error("groups", "a group's faults are an array of fault ids");
          continue;
        }
        for (const auto& m : *members) {
          if (m.is_string()) {
            group.faults.push_back(m.get<std::string>());
          } else if (m.is_object() && m.contains("id") && m["id"].is_string()) {
            group.faults.push_back(m["id"].get<std::string>());
          } else {
            r.error("groups", "a group member is a fault id");
          }
        }
        h.groups.push_back(std::move(group));
      }
    }
  }
  if (r.failed())
    return core::fail(core::ErrorKind::parse, fmt::format("{}: invalid health", file), r.diags());
  return h;
}

core::Result<Health> resolve_health(const HealthFile& file, const fml::CompiledModel& model) {
  Health h;
  h.labels.assign(model.faults.size(), FaultLabel::unknown);
  std::vector<std::string> known;
  for (const auto& f : model.faults) known.push_back(f.id);
  core::Diagnostics d;
  auto index = [&](const std::string& id) -> std::size_t {
    std::size_t i = model.fault_index(id);
    if (i == fml::kNone)
      d.error({file.file, 0, 0}, fmt::format("unknown fault '{}'", id),
              core::did_you_mean(id, known));
    return i;
  };
  for (const auto& [id, label] : file.labels)
    if (auto i = index(id); i != fml::kNone) h.labels[i] = label;
  for (const auto& g : file.groups) {
    AmbiguityGroup group;
    for (const auto& id : g.faults)
      if (auto i = index(id); i != fml::kNone) group.faults.push_back(i);
    std::sort(group.faults.begin(), group.faults.end());
    group.faults.erase(std::unique(group.faults.begin(), group.faults.end()), group.faults.end());
    group.ranked_procedures = g.procedures;
    for (std::size_t f : group.faults)
      if (h.labels[f] == FaultLabel::unknown || h.labels[f] == FaultLabel::good)
        h.labels[f] = FaultLabel::suspect;
    if (!group.faults.empty()) h.groups.push_back(std::move(group));
  }
  if (d.has_errors())
    return core::fail(core::ErrorKind::usage,
                      fmt::format("{}: health does not match the model", file.file), d);
  return h;
}

}  // namespace haven::planning
