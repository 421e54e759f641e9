#include "haven/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"

namespace haven::sim {

namespace {

// Collects every problem of one scenario file; values that fail keep their defaults.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  core::SourceLocation at(const YAML::Node& n) const {
    const auto m = n.Mark();
    return {file_, static_cast<std::uint32_t>(m.line + 1),
            static_cast<std::uint32_t>(m.column + 1)};
  }

  // Reports keys of `map` that are not in `known`.
  void keys(const YAML::Node& map, const std::vector<std::string>& known, std::string_view what) {
    for (const auto& kv : map) {
      const auto key = kv.first.as<std::string>("");
      if (std::find(known.begin(), known.end(), key) == known.end())
        diags_.error(at(kv.first), fmt::format("unknown key '{}' in {}", key, what),
                     core::did_you_mean(key, known));
    }
  }

  bool map(const YAML::Node& n, std::string_view what) {
    if (n.IsMap()) return true;
    diags_.error(at(n), fmt::format("{}: expected a mapping", what));
    return false;
  }

  std::optional<std::string> string(const YAML::Node& parent, const char* key, bool required) {
    const YAML::Node n = parent[key];
    if (!n) {
      if (required) diags_.error(at(parent), fmt::format("missing required key '{}'", key));
      return std::nullopt;
    }
    if (!n.IsScalar()) {
      diags_.error(at(n), fmt::format("'{}': expected a string", key));
      return std::nullopt;
    }
    return n.Scalar();
  }

  std::optional<double> number(const YAML::Node& parent, const char* key, double min, double max) {
    const YAML::Node n = parent[key];
    if (!n) return std::nullopt;
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      diags_.error(at(n), fmt::format("'{}': expected a number", key));
      return std::nullopt;
    }
    if (v < min || v > max) {
      diags_.error(at(n), fmt::format("'{}': {} is outside [{}, {}]", key, v, min, max));
      return std::nullopt;
    }
    return v;
  }

  core::Diagnostics& diags() { return diags_; }

 private:
  std::string file_;
  core::Diagnostics diags_;
};

std::filesystem::path relative_to(const std::filesystem::path& scenario, const std::string& path) {
  const std::filesystem::path p(path);
  return p.is_absolute() ? p : scenario.parent_path() / p;
}

}  // namespace

core::Result<Scenario> parse_scenario(std::string_view text, const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    core::Diagnostics d;
    d.error({file.string(), static_cast<std::uint32_t>(e.mark.line + 1),
             static_cast<std::uint32_t>(e.mark.column + 1)},
            e.msg);
    return core::fail(core::ErrorKind::parse, file.string() + ": not a YAML document", d);
  }
  Reader r(file.string());
  Scenario s;
  s.file = file;
  if (!root || !root.IsMap()) {
    r.diags().error({file.string(), 1, 1}, "a scenario is a mapping with keys scenario, model, …");
    return core::fail(core::ErrorKind::parse, file.string() + ": not a scenario", r.diags());
  }
  try {
    r.keys(root,
           {"scenario", "name", "model", "monitors", "world", "mission", "aircraft", "start", "sim",
            "search", "faults", "messages"},
           "a scenario");
    if (!root["scenario"])
      r.diags().error(r.at(root), "missing 'scenario: 1' (the format version)");
    else
      r.number(root, "scenario", 1, 1);
    s.name = r.string(root, "name", false).value_or(file.stem().string());
    if (auto p = r.string(root, "model", true)) s.model = relative_to(file, *p);
    if (auto p = r.string(root, "monitors", true)) s.monitors = relative_to(file, *p);
    if (auto p = r.string(root, "aircraft", true)) s.aircraft = relative_to(file, *p);
    s.mission = r.string(root, "mission", false).value_or("");
    if (const YAML::Node w = root["world"]; !w) {
      r.diags().error(r.at(root), "missing required key 'world' (a file or a list of files)");
    } else if (w.IsScalar()) {
      s.world.push_back(relative_to(file, w.Scalar()));
    } else if (w.IsSequence()) {
      for (const auto& item : w) {
        if (item.IsScalar())
          s.world.push_back(relative_to(file, item.Scalar()));
        else
          r.diags().error(r.at(item), "world: expected a file name");
      }
    } else {
      r.diags().error(r.at(w), "world: expected a file or a list of files");
    }
    if (const YAML::Node st = root["start"]; st && r.map(st, "start")) {
      r.keys(st, {"waypoint", "soc"}, "start");
      if (auto v = r.number(st, "waypoint", 0, 1e6))
        s.start_waypoint = static_cast<std::size_t>(*v);
      if (auto v = r.number(st, "soc", 0, 1)) s.start_soc_fraction = *v;
    }
    if (const YAML::Node sim = root["sim"]; sim && r.map(sim, "sim")) {
      r.keys(sim, {"dt_s", "duration_s", "seed", "wind", "noise"}, "sim");
      if (auto v = r.number(sim, "dt_s", 0.01, 1.0)) s.dt_s = *v;
      if (auto v = r.number(sim, "duration_s", 1, 86400)) s.duration_s = *v;
      if (auto v = r.number(sim, "seed", 0, 9.0e15)) s.seed = static_cast<std::uint64_t>(*v);
      if (const YAML::Node w = sim["wind"]; w && r.map(w, "wind")) {
        r.keys(w, {"east_mps", "north_mps"}, "wind");
        s.wind.east_mps = r.number(w, "east_mps", -50, 50).value_or(0);
        s.wind.north_mps = r.number(w, "north_mps", -50, 50).value_or(0);
      }
      if (const YAML::Node n = sim["noise"]; n && r.map(n, "noise")) {
        r.keys(n, {"baro_sigma_m", "gps_sigma_m", "lidar_sigma_m", "imu_sigma_mps2"}, "noise");
        s.noise.baro_sigma_m = r.number(n, "baro_sigma_m", 0, 100).value_or(s.noise.baro_sigma_m);
        s.noise.gps_sigma_m = r.number(n, "gps_sigma_m", 0, 100).value_or(s.noise.gps_sigma_m);
        s.noise.lidar_sigma_m =
            r.number(n, "lidar_sigma_m", 0, 100).value_or(s.noise.lidar_sigma_m);
        s.noise.imu_sigma_mps2 =
            r.number(n, "imu_sigma_mps2", 0, 100).value_or(s.noise.imu_sigma_mps2);
      }
    }
    if (const YAML::Node se = root["search"]; se && r.map(se, "search")) {
      r.keys(se, {"mode", "max_nodes"}, "search");
      if (auto m = r.string(se, "mode", false)) {
        if (*m == "first" || *m == "best")
          s.search = *m;
        else
          r.diags().error(r.at(se["mode"]),
                          fmt::format("search mode '{}': expected first or best", *m));
      }
      if (auto v = r.number(se, "max_nodes", 1, 1e9))
        s.search_max_nodes = static_cast<std::size_t>(*v);
    }
    if (const YAML::Node faults = root["faults"]; faults) {
      if (!faults.IsSequence()) r.diags().error(r.at(faults), "faults: expected a list");
      for (const auto& f : faults) {
        if (!r.map(f, "a fault")) continue;
        TruthFault tf;
        tf.source = r.at(f);
        r.keys(f,
               {"at_s", "kind", "sensor", "magnitude", "rate_per_s", "capacity_factor",
                "resistance_factor", "value"},
               "a fault");
        if (auto v = r.number(f, "at_s", 0, 1e7))
          tf.at_s = *v;
        else if (!f["at_s"])
          r.diags().error(tf.source, "a fault needs 'at_s' (seconds into the flight)");
        const auto kind = r.string(f, "kind", true);
        if (kind && *kind == "battery_weak") {
          tf.kind = TruthFaultKind::battery_weak;
          tf.capacity_factor = r.number(f, "capacity_factor", 0.01, 1).value_or(0.5);
          tf.resistance_factor = r.number(f, "resistance_factor", 1, 100).value_or(1.5);
        } else if (kind && *kind == "motor_loss") {
          tf.kind = TruthFaultKind::motor_loss;
        } else if (kind) {
          const auto sk = sensor_fault_from_name(*kind);
          if (!sk) {
            const std::vector<std::string> known{"stuck", "bias",         "drift",     "dropout",
                                                 "noise", "battery_weak", "motor_loss"};
            r.diags().error(r.at(f["kind"]), fmt::format("unknown fault kind '{}'", *kind),
                            core::did_you_mean(*kind, known));
          } else {
            tf.kind = TruthFaultKind::sensor;
            tf.sensor.kind = *sk;
            const auto sensor = r.string(f, "sensor", true);
            if (sensor) {
              if (auto sn = sensor_from_name(*sensor))
                tf.sensor.sensor = *sn;
              else
                r.diags().error(r.at(f["sensor"]), fmt::format("unknown sensor '{}'", *sensor),
                                core::did_you_mean(*sensor, std::vector<std::string>{
                                                                "baro", "gps", "lidar", "imu"}));
            }
            tf.sensor.start_s = tf.at_s;
            tf.sensor.magnitude = r.number(f, "magnitude", -1e4, 1e4).value_or(0);
            tf.sensor.rate_per_s = r.number(f, "rate_per_s", -1e3, 1e3).value_or(0);
            tf.sensor.stuck_value = r.number(f, "value", -1e4, 1e4);
          }
        }
        s.faults.push_back(tf);
      }
    }
    if (const YAML::Node messages = root["messages"]; messages) {
      if (!messages.IsSequence()) r.diags().error(r.at(messages), "messages: expected a list");
      for (const auto& m : messages) {
        if (!r.map(m, "a message")) continue;
        GroundMessage gm;
        gm.source = r.at(m);
        r.keys(m, {"at_s", "kind", "file", "site", "mission"}, "a message");
        if (auto v = r.number(m, "at_s", 0, 1e7))
          gm.at_s = *v;
        else if (!m["at_s"])
          r.diags().error(gm.source, "a message needs 'at_s'");
        const auto kind = r.string(m, "kind", true);
        if (kind && *kind == "reserve_volumes") {
          gm.kind = GroundMessageKind::reserve_volumes;
          if (auto p = r.string(m, "file", true)) gm.file = relative_to(file, *p);
        } else if (kind && *kind == "close_site") {
          gm.kind = GroundMessageKind::close_site;
          gm.site = r.string(m, "site", true).value_or("");
        } else if (kind && *kind == "new_mission") {
          gm.kind = GroundMessageKind::new_mission;
          if (auto p = r.string(m, "file", true)) gm.file = relative_to(file, *p);
          gm.mission = r.string(m, "mission", false).value_or("");
        } else if (kind) {
          r.diags().error(
              r.at(m["kind"]), fmt::format("unknown message kind '{}'", *kind),
              core::did_you_mean(
                  *kind, std::vector<std::string>{"reserve_volumes", "close_site", "new_mission"}));
        }
        s.messages.push_back(gm);
      }
    }
  } catch (const YAML::Exception& e) {
    r.diags().error({file.string(), static_cast<std::uint32_t>(e.mark.line + 1),
                     static_cast<std::uint32_t>(e.mark.column + 1)},
                    e.msg);
  }
  if (r.diags().has_errors())
    return core::fail(core::ErrorKind::parse, file.string() + ": invalid scenario", r.diags());
  std::stable_sort(s.faults.begin(), s.faults.end(),
                   [](const auto& a, const auto& b) { return a.at_s < b.at_s; });
  std::stable_sort(s.messages.begin(), s.messages.end(),
                   [](const auto& a, const auto& b) { return a.at_s < b.at_s; });
  return s;
}

core::Result<Scenario> load_scenario(const std::filesystem::path& file) {
  auto text = core::read_text_file(file);
  if (!text) return std::unexpected(text.error());
  return parse_scenario(*text, file);
}

}  // namespace haven::sim
