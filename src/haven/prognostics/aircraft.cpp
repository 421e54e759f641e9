#include "haven/prognostics/aircraft.hpp"

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"

namespace haven::prognostics {

Predictor Aircraft::predictor() const { return Predictor(PowerModel(rotorcraft), battery); }

Limits Aircraft::nominal_limits() const {
  return Limits{.reserve_soc_fraction = reserves.nominal_reserve_soc,
                .min_voltage_v = reserves.nominal_min_cell_v * cell_count_series,
                .max_current_a = max_current_a,
                .touchdown_reserve_soc_fraction = reserves.nominal_touchdown_soc,
                .hover_allowance_s = reserves.hover_allowance_s};
}

Limits Aircraft::pessimistic_limits() const {
  return Limits{.reserve_soc_fraction = reserves.pessimistic_reserve_soc,
                .min_voltage_v = reserves.pessimistic_min_cell_v * cell_count_series,
                .max_current_a = max_current_a,
                .touchdown_reserve_soc_fraction = reserves.pessimistic_touchdown_soc,
                .hover_allowance_s = reserves.hover_allowance_s};
}

namespace {

// Bounds the walk over hostile input (aliases can name one subtree many times).
constexpr std::size_t kMaxOcvPoints = 10'000;

struct Field {
  YAML::Node key;
  YAML::Node value;
};

class Reader {
 public:
  Reader(std::string file, core::Diagnostics& diagnostics)
      : file_(std::move(file)), diagnostics_(diagnostics) {}

  core::SourceLocation at(const YAML::Node& node) const {
    const YAML::Mark mark = node.Mark();
    if (mark.is_null() || mark.line < 0) return {file_, 0, 0};
    return {file_, static_cast<std::uint32_t>(mark.line + 1),
            static_cast<std::uint32_t>(mark.column + 1)};
  }
  void error(const YAML::Node& node, std::string message, std::string hint = {}) {
    diagnostics_.error(at(node), std::move(message), std::move(hint));
  }

  // The keys of a map, each checked against `allowed`; reports unknown, duplicate and
  // missing required keys. Returns an empty map when `node` is not a map.
  std::map<std::string, Field> fields(const YAML::Node& node, const std::string& what,
                                      const std::vector<std::string>& allowed,
                                      const std::vector<std::string>& required) {
    std::map<std::string, Field> out;
    if (!node.IsMap()) {
      error(node, fmt::format("{} must be a map", what));
      return out;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar()) {
        error(key, fmt::format("{}: keys must be names", what));
        continue;
      }
      const std::string name = key.Scalar();
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        error(key, fmt::format("{}: unknown key '{}'", what, name),
              core::did_you_mean(name, allowed));
        continue;
      }
      if (out.contains(name)) {
        error(key, fmt::format("{}: duplicate key '{}'", what, name));
        continue;
      }
      out.emplace(name, Field{key, it->second});
    }
    for (const std::string& name : required)
      if (!out.contains(name)) error(node, fmt::format("{}: missing key '{}'", what, name));
    return out;
  }

  // A finite number in [lo, hi] (hi may be infinite); reports and returns `fallback` otherwise.
  double number(const std::map<std::string, Field>& f, const std::string& key,
                const std::string& what, double lo, double hi, double fallback,
                bool lo_open = false) {
    const auto it = f.find(key);
    if (it == f.end()) return fallback;
    return number_of(it->second.value, fmt::format("{}.{}", what, key), lo, hi, fallback, lo_open);
  }

  double number_of(const YAML::Node& node, const std::string& what, double lo, double hi,
                   double fallback, bool lo_open = false) {
    if (!node.IsScalar()) {
      error(node, fmt::format("{} must be a number", what));
      return fallback;
    }
    const std::string& text = node.Scalar();
    double value = 0.0;
    std::size_t used = 0;
    try {
      value = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(value)) {
      error(node, fmt::format("{} must be a finite number, got '{}'", what, text));
      return fallback;
    }
    const bool below = lo_open ? value <= lo : value < lo;
    if (below || value > hi) {
      const std::string range = std::isinf(hi)
                                    ? fmt::format("{} {}", lo_open ? ">" : ">=", lo)
                                    : fmt::format("in {}{}, {}]", lo_open ? "(" : "[", lo, hi);
      error(node, fmt::format("{} must be {}, got {}", what, range, text));
      return fallback;
    }
    return value;
  }

  int integer(const std::map<std::string, Field>& f, const std::string& key,
              const std::string& what, int lo, int hi, int fallback) {
    const auto it = f.find(key);
    if (it == f.end()) return fallback;
    const double v = number_of(it->second.value, fmt::format("{}.{}", what, key), lo, hi, fallback);
    if (v != std::floor(v)) {
      error(it->second.value, fmt::format("{}.{} must be a whole number", what, key));
      return fallback;
    }
    return static_cast<int>(v);
  }

  bool boolean(const std::map<std::string, Field>& f, const std::string& key,
               const std::string& what, bool fallback) {
    const auto it = f.find(key);
    if (it == f.end()) return fallback;
    const YAML::Node& node = it->second.value;
    if (node.IsScalar()) {
      const std::string& t = node.Scalar();
      if (t == "true") return true;
      if (t == "false") return false;
    }
    error(node, fmt::format("{}.{} must be true or false", what, key));
    return fallback;
  }

  std::string text(const std::map<std::string, Field>& f, const std::string& key,
                   const std::string& what, std::string fallback) {
    const auto it = f.find(key);
    if (it == f.end()) return fallback;
    if (!it->second.value.IsScalar()) {
      error(it->second.value, fmt::format("{}.{} must be text", what, key));
      return fallback;
    }
    return it->second.value.Scalar();
  }

  void read(const YAML::Node& root, Aircraft& a) {
    auto top =
        fields(root, "aircraft",
               {"name", "mass_kg", "air_density_kgpm3", "rotors", "efficiency", "drag_area_m2",
                "avionics_power_w", "speeds", "battery", "reserves", "uncertainty"},
               {"name", "mass_kg", "rotors", "efficiency", "speeds", "battery"});
    if (root.IsMap() == false) return;
    a.name = text(top, "name", "aircraft", "");
    RotorcraftParams& r = a.rotorcraft;
    r.mass_kg = number(top, "mass_kg", "aircraft", 0.0, 1e5, 1.0, true);
    r.air_density_kgpm3 =
        number(top, "air_density_kgpm3", "aircraft", 0.0, 5.0, kSeaLevelAirDensityKgpm3, true);
    r.drag_area_m2 = number(top, "drag_area_m2", "aircraft", 0.0, 1e3, 0.0);
    r.avionics_power_w = number(top, "avionics_power_w", "aircraft", 0.0, 1e6, 0.0);
    if (auto it = top.find("rotors"); it != top.end()) {
      auto f = fields(it->second.value, "rotors", {"count", "radius_m"}, {"count", "radius_m"});
      r.rotor_count = integer(f, "count", "rotors", 1, 64, 1);
      r.rotor_radius_m = number(f, "radius_m", "rotors", 0.0, 100.0, 0.1, true);
    }
    if (auto it = top.find("efficiency"); it != top.end()) {
      auto f = fields(it->second.value, "efficiency", {"hover", "climb"}, {"hover", "climb"});
      r.hover_efficiency = number(f, "hover", "efficiency", 0.0, 1.0, 0.5, true);
      r.climb_efficiency = number(f, "climb", "efficiency", 0.0, 1.0, 0.5, true);
    }
    if (auto it = top.find("speeds"); it != top.end()) {
      auto f = fields(
          it->second.value, "speeds",
          {"cruise_mps", "max_mps", "max_climb_mps", "max_descent_mps", "landing_descent_mps"},
          {"cruise_mps", "max_mps", "max_climb_mps", "max_descent_mps"});
      SpeedLimits& s = a.speeds;
      s.cruise_speed_mps = number(f, "cruise_mps", "speeds", 0.0, 1e3, 1.0, true);
      s.max_speed_mps = number(f, "max_mps", "speeds", 0.0, 1e3, 1.0, true);
      s.max_climb_mps = number(f, "max_climb_mps", "speeds", 0.0, 1e3, 1.0, true);
      s.max_descent_mps = number(f, "max_descent_mps", "speeds", 0.0, 1e3, 1.0, true);
      s.landing_descent_mps =
          number(f, "landing_descent_mps", "speeds", 0.0, 1e3, s.max_descent_mps, true);
      if (f.contains("cruise_mps") && f.contains("max_mps") && s.cruise_speed_mps > s.max_speed_mps)
        error(f.at("cruise_mps").value, "speeds.cruise_mps must not exceed speeds.max_mps");
    }
    if (auto it = top.find("battery"); it != top.end()) read_battery(it->second.value, a);
    if (auto it = top.find("reserves"); it != top.end()) {
      auto f = fields(it->second.value, "reserves",
                      {"nominal_reserve_soc", "pessimistic_reserve_soc", "nominal_touchdown_soc",
                       "pessimistic_touchdown_soc", "nominal_min_cell_v", "pessimistic_min_cell_v",
                       "hover_allowance_s"},
                      {});
      Reserves& s = a.reserves;
      s.nominal_reserve_soc =
          number(f, "nominal_reserve_soc", "reserves", 0, 1, s.nominal_reserve_soc);
      s.pessimistic_reserve_soc =
          number(f, "pessimistic_reserve_soc", "reserves", 0, 1, s.pessimistic_reserve_soc);
      s.nominal_touchdown_soc =
          number(f, "nominal_touchdown_soc", "reserves", 0, 1, s.nominal_touchdown_soc);
      s.pessimistic_touchdown_soc =
          number(f, "pessimistic_touchdown_soc", "reserves", 0, 1, s.pessimistic_touchdown_soc);
      s.nominal_min_cell_v =
          number(f, "nominal_min_cell_v", "reserves", 0, 10, s.nominal_min_cell_v);
      s.pessimistic_min_cell_v =
          number(f, "pessimistic_min_cell_v", "reserves", 0, 10, s.pessimistic_min_cell_v);
      s.hover_allowance_s =
          number(f, "hover_allowance_s", "reserves", 0, 3600, s.hover_allowance_s);
    }
    if (auto it = top.find("uncertainty"); it != top.end()) {
      auto f = fields(it->second.value, "uncertainty",
                      {"hover_factor", "forward_factor_one", "capacity_factor", "resistance_factor",
                       "worst_wind_mps", "start_soc_sigma"},
                      {});
      Uncertainty& u = a.uncertainty;
      u.hover_factor = number(f, "hover_factor", "uncertainty", 1.0, 10.0, u.hover_factor);
      u.forward_factor_one = boolean(f, "forward_factor_one", "uncertainty", u.forward_factor_one);
      u.capacity_factor =
          number(f, "capacity_factor", "uncertainty", 0.0, 1.0, u.capacity_factor, true);
      u.resistance_factor =
          number(f, "resistance_factor", "uncertainty", 1.0, 100.0, u.resistance_factor);
      u.worst_wind_mps = number(f, "worst_wind_mps", "uncertainty", 0.0, 200.0, u.worst_wind_mps);
      u.start_soc_sigma = number(f, "start_soc_sigma", "uncertainty", 0.0, 0.5, u.start_soc_sigma);
    }
  }

  void read_battery(const YAML::Node& node, Aircraft& a) {
    if (!node.IsMap()) {
      error(node, "battery must be a map");
      return;
    }
    const YAML::Node form_node = node["form"];
    std::string form = form_node && form_node.IsScalar() ? form_node.Scalar() : "";
    BatteryParams& b = a.battery;
    if (form == "parametric") {
      b.form = BatteryForm::parametric;
      auto f = fields(
          node, "battery",
          {"form", "series", "energy_j", "v_l_v", "lambda", "gamma", "mu_v", "beta",
           "resistance_ohm", "max_current_a"},
          {"series", "energy_j", "v_l_v", "lambda", "gamma", "mu_v", "beta", "resistance_ohm"});
      ParametricBattery& p = b.parametric;
      const ParametricBattery d = sierra_2019_3s();
      a.cell_count_series = integer(f, "series", "battery", 1, 1000, 3);
      p.energy_j = number(f, "energy_j", "battery", 0.0, 1e12, d.energy_j, true);
      p.v_l_v = number(f, "v_l_v", "battery", 0.0, 1e4, d.v_l_v, true);
      p.lambda = number(f, "lambda", "battery", 0.0, 1.0, d.lambda, true);
      p.gamma = number(f, "gamma", "battery", 0.0, 1e3, d.gamma);
      p.mu_v = number(f, "mu_v", "battery", 0.0, 1e4, d.mu_v);
      p.beta = number(f, "beta", "battery", 0.0, 1e3, d.beta);
      p.resistance_ohm = number(f, "resistance_ohm", "battery", 0.0, 1e3, d.resistance_ohm);
      a.max_current_a = number(f, "max_current_a", "battery", 0.0, 1e6,
                               std::numeric_limits<double>::infinity(), true);
      return;
    }
    if (form != "cell_pack") {
      error(form_node ? form_node : node, "battery.form must be 'parametric' or 'cell_pack'",
            form.empty()
                ? ""
                : core::did_you_mean(form, std::vector<std::string>{"parametric", "cell_pack"}));
      return;
    }
    b.form = BatteryForm::cell_pack;
    auto f = fields(node, "battery",
                    {"form", "series", "parallel", "cell_capacity_ah", "cell_resistance_ohm",
                     "peukert_exponent", "peukert_rated_hours", "max_current_a", "cell_ocv"},
                    {"series", "parallel", "cell_capacity_ah", "cell_resistance_ohm", "cell_ocv"});
    CellPack& c = b.pack;
    c.series = integer(f, "series", "battery", 1, 1000, 1);
    c.parallel = integer(f, "parallel", "battery", 1, 1000, 1);
    a.cell_count_series = c.series;
    c.cell_capacity_ah = number(f, "cell_capacity_ah", "battery", 0.0, 1e6, 1.0, true);
    c.cell_resistance_ohm = number(f, "cell_resistance_ohm", "battery", 0.0, 100.0, 0.0);
    c.peukert_exponent = number(f, "peukert_exponent", "battery", 1.0, 2.0, 1.0);
    c.peukert_rated_hours = number(f, "peukert_rated_hours", "battery", 0.0, 1e4, 1.0, true);
    a.max_current_a = number(f, "max_current_a", "battery", 0.0, 1e6,
                             std::numeric_limits<double>::infinity(), true);
    if (auto it = f.find("cell_ocv"); it != f.end()) read_ocv(it->second.value, c);
  }

  void read_ocv(const YAML::Node& node, CellPack& c) {
    if (!node.IsSequence()) {
      error(node, "battery.cell_ocv must be a list of [soc_fraction, voltage_v] pairs");
      return;
    }
    if (node.size() > kMaxOcvPoints) {
      error(node, fmt::format("battery.cell_ocv has more than {} points", kMaxOcvPoints));
      return;
    }
    bool good = true;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const YAML::Node item = node[i];
      if (!item.IsSequence() || item.size() != 2) {
        error(item,
              fmt::format("battery.cell_ocv[{}] must be a pair [soc_fraction, voltage_v]", i));
        good = false;
        continue;
      }
      const double soc = number_of(item[0], fmt::format("battery.cell_ocv[{}] soc", i), 0, 1, -1);
      const double v =
          number_of(item[1], fmt::format("battery.cell_ocv[{}] voltage", i), 0, 100, -1, true);
      if (soc < 0 || v < 0) {
        good = false;
        continue;
      }
      if (!c.cell_ocv.empty() && soc <= c.cell_ocv.back().soc_fraction) {
        error(item, fmt::format("battery.cell_ocv[{}]: SoC must increase strictly", i));
        good = false;
      } else if (!c.cell_ocv.empty() && v < c.cell_ocv.back().voltage_v) {
        error(item, fmt::format("battery.cell_ocv[{}]: voltage must not decrease with SoC", i));
        good = false;
      }
      c.cell_ocv.push_back({soc, v});
    }
    if (!good) return;
    if (c.cell_ocv.size() < 11) {
      error(node,
            fmt::format("battery.cell_ocv needs at least 11 points, got {}", c.cell_ocv.size()));
      return;
    }
    if (c.cell_ocv.front().soc_fraction != 0.0 || c.cell_ocv.back().soc_fraction != 1.0)
      error(node, "battery.cell_ocv must run from SoC 0 to SoC 1");
  }

 private:
  std::string file_;
  core::Diagnostics& diagnostics_;
};

}  // namespace

core::Result<Aircraft> parse_aircraft(std::string_view text, std::string_view file) {
  core::Diagnostics diagnostics;
  Aircraft aircraft;
  const std::string name(file);
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    Reader reader(name, diagnostics);
    if (!root || root.IsNull()) {
      diagnostics.error({name, 1, 1},
                        "empty aircraft profile: expected a map with name, mass_kg, rotors, ...");
    } else {
      reader.read(root, aircraft);
    }
  } catch (const YAML::Exception& e) {
    core::SourceLocation where{name, 0, 0};
    if (!e.mark.is_null() && e.mark.line >= 0) {
      where.line = static_cast<std::uint32_t>(e.mark.line + 1);
      where.column = static_cast<std::uint32_t>(e.mark.column + 1);
    }
    diagnostics.error(where, fmt::format("YAML syntax: {}", e.msg));
    return core::fail(core::ErrorKind::parse, fmt::format("cannot parse aircraft profile {}", name),
                      std::move(diagnostics));
  }
  if (diagnostics.has_errors())
    return core::fail(
        core::ErrorKind::parse,
        fmt::format("aircraft profile {}: {} problem(s)", name, diagnostics.error_count()),
        std::move(diagnostics));
  return aircraft;
}

core::Result<Aircraft> load_aircraft(const std::string& path) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_aircraft(*text, path);
}

}  // namespace haven::prognostics
