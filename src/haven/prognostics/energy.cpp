#include "haven/prognostics/energy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace haven::prognostics {

namespace {
constexpr double kSecondsPerHour = 3600.0;
// The state of charge is a fraction; bisection to 1e-12 of it is far below any event's meaning.
constexpr int kBisectionSteps = 48;
// The cell form's RK4 step is halved near the no-solution boundary down to this, then it stops.
constexpr double kMinStepS = 1e-3;
}  // namespace

// ---------------------------------------------------------------------------------------------
PowerModel::PowerModel(const RotorcraftParams& params) : params_(params) {
  disk_area_m2_ =
      params.rotor_count * std::numbers::pi * params.rotor_radius_m * params.rotor_radius_m;
  thrust_n_ = params.mass_kg * kGravityMps2;
  const double two_rho_a = 2.0 * params.air_density_kgpm3 * disk_area_m2_;
  if (two_rho_a > 0.0 && params.hover_efficiency > 0.0) {
    v_h_mps_ = std::sqrt(thrust_n_ / two_rho_a);
    rotor_hover_power_w_ =
        std::pow(thrust_n_, 1.5) / std::sqrt(two_rho_a) / params.hover_efficiency;
    drag_coefficient_ =
        0.5 * params.air_density_kgpm3 * params.drag_area_m2 / params.hover_efficiency;
  }
  hover_power_w_ = rotor_hover_power_w_ + params.avionics_power_w;
}

double PowerModel::forward_factor(double airspeed_mps) const {
  if (v_h_mps_ <= 0.0) return 1.0;
  // v_i^4 + V^2 v_i^2 - v_h^4 = 0 is a quadratic in v_i^2; take its positive root.
  const double v2 = airspeed_mps * airspeed_mps;
  const double vh2 = v_h_mps_ * v_h_mps_;
  // Written as 2 v_h^4 / (V^2 + sqrt(V^4 + 4 v_h^4)) to avoid cancellation at high speed.
  const double vi2 = 2.0 * vh2 * vh2 / (v2 + std::sqrt(v2 * v2 + 4.0 * vh2 * vh2));
  return std::sqrt(vi2) / v_h_mps_;
}

double PowerModel::power_w(double airspeed_mps, double climb_mps, PowerFactors factors) const {
  const double v = std::abs(airspeed_mps);
  // Descent: momentum theory fails in the vortex-ring state, so no benefit is taken from it nor
  // from translational lift (forward factor 1): never below hover.
  const bool no_lift_benefit = factors.forward_factor_one || climb_mps < 0.0;
  const double ff = no_lift_benefit ? 1.0 : forward_factor(v);
  double p = factors.hover_factor * (rotor_hover_power_w_ * ff + params_.avionics_power_w) +
             drag_coefficient_ * v * v * v;
  if (climb_mps > 0.0 && params_.climb_efficiency > 0.0)
    p += thrust_n_ * climb_mps / params_.climb_efficiency;
  return p;
}

// ---------------------------------------------------------------------------------------------
ParametricBattery sierra_2019_3s() {
  return ParametricBattery{.energy_j = 202426.858,
                           .v_l_v = 11.148,
                           .lambda = 0.046,
                           .gamma = 3.355,
                           .mu_v = 2.759,
                           .beta = 8.482,
                           .resistance_ohm = 0.027};
}

Battery::Battery(const BatteryParams& params) : form_(params.form) {
  if (form_ == BatteryForm::parametric) {
    p_ = params.parametric;
    log_lambda_gamma_ = p_.lambda > 0.0 ? std::log(p_.lambda) * p_.gamma : 0.0;
    resistance_ohm_ = p_.resistance_ohm;
    energy_j_ = p_.energy_j;
    // Mean OCV by the trapezoid rule, only to give a nominal charge.
    double sum = 0.0;
    constexpr int kN = 100;
    for (int i = 0; i <= kN; ++i) {
      const double w = (i == 0 || i == kN) ? 0.5 : 1.0;
      sum += w * ocv_v(static_cast<double>(i) / kN);
    }
    const double mean_v = sum / kN;
    charge_c_ = mean_v > 0.0 ? energy_j_ / mean_v : 0.0;
    series_ = 0;
    return;
  }
  const CellPack& pack = params.pack;
  series_ = pack.series;
  ocv_.reserve(pack.cell_ocv.size());
  for (const OcvPoint& point : pack.cell_ocv)
    ocv_.push_back({point.soc_fraction, point.voltage_v * pack.series});
  resistance_ohm_ =
      pack.parallel > 0 ? pack.cell_resistance_ohm * pack.series / pack.parallel : 0.0;
  charge_c_ = pack.cell_capacity_ah * pack.parallel * kSecondsPerHour;
  double area = 0.0;  // integral of V_oc over SoC, V
  for (std::size_t i = 1; i < ocv_.size(); ++i)
    area += 0.5 * (ocv_[i].voltage_v + ocv_[i - 1].voltage_v) *
            (ocv_[i].soc_fraction - ocv_[i - 1].soc_fraction);
  energy_j_ = charge_c_ * area;
  peukert_exponent_ = pack.peukert_exponent > 0.0 ? pack.peukert_exponent : 1.0;
  const double rated_h = pack.peukert_rated_hours > 0.0 ? pack.peukert_rated_hours : 1.0;
  peukert_reference_a_ = pack.cell_capacity_ah * pack.parallel / rated_h;
  if (peukert_reference_a_ <= 0.0) peukert_reference_a_ = 1.0;
}

double Battery::ocv_v(double soc_fraction) const {
  const double s = std::clamp(soc_fraction, 0.0, 1.0);
  if (form_ == BatteryForm::parametric)
    return p_.v_l_v - std::exp(log_lambda_gamma_ * s) - p_.mu_v * std::exp(-p_.beta * std::sqrt(s));
  if (ocv_.empty()) return 0.0;
  if (s <= ocv_.front().soc_fraction) return ocv_.front().voltage_v;
  if (s >= ocv_.back().soc_fraction) return ocv_.back().voltage_v;
  const auto it = std::upper_bound(ocv_.begin(), ocv_.end(), s,
                                   [](double x, const OcvPoint& p) { return x < p.soc_fraction; });
  const OcvPoint& hi = *it;
  const OcvPoint& lo = *(it - 1);
  const double w = (s - lo.soc_fraction) / (hi.soc_fraction - lo.soc_fraction);
  return lo.voltage_v + w * (hi.voltage_v - lo.voltage_v);
}

std::optional<double> Battery::current_a(double soc_fraction, double power_w,
                                         BatteryFactors f) const {
  if (std::isnan(power_w)) return std::nullopt;  // an undefined demand cannot be met
  const double p = std::max(power_w, 0.0);
  const double v_oc = ocv_v(soc_fraction);
  const double r = resistance_ohm(f);
  const double disc = v_oc * v_oc - 4.0 * r * p;
  if (disc < 0.0 || v_oc <= 0.0) {
    if (p == 0.0) return 0.0;
    return std::nullopt;
  }
  // (V_oc - sqrt(disc)) / 2R rewritten without cancellation; also right for R = 0.
  return 2.0 * p / (v_oc + std::sqrt(disc));
}

double Battery::loaded_voltage_v(double soc_fraction, double current_a, BatteryFactors f) const {
  return ocv_v(soc_fraction) - current_a * resistance_ohm(f);
}

double Battery::soc_rate_per_s(double power_w, double current_a, BatteryFactors f) const {
  if (form_ == BatteryForm::parametric) {
    const double e = energy_j(f);
    return e > 0.0 ? -std::max(power_w, 0.0) / e : 0.0;
  }
  const double q = charge_c(f);
  if (q <= 0.0 || current_a <= 0.0) return 0.0;
  double effective_a = current_a;
  if (peukert_exponent_ != 1.0)
    effective_a = current_a * std::pow(current_a / peukert_reference_a_, peukert_exponent_ - 1.0);
  return -effective_a / q;
}

// ---------------------------------------------------------------------------------------------
double airspeed_mps(const Segment& segment) {
  return std::hypot(segment.ground_speed_mps + segment.headwind_mps, segment.crosswind_mps);
}

std::string_view to_string(EventKind kind) {
  switch (kind) {
    case EventKind::reserve: return "reserve";
    case EventKind::voltage_cutoff: return "voltage_cutoff";
    case EventKind::current_limit: return "current_limit";
    case EventKind::no_solution: return "no_solution";
    case EventKind::depleted: return "depleted";
  }
  return "unknown";
}

Perturbation Uncertainty::corner() const {
  return Perturbation{
      .power = {.hover_factor = hover_factor, .forward_factor_one = forward_factor_one},
      .battery = {.capacity_factor = capacity_factor, .resistance_factor = resistance_factor},
      .wind_mps = worst_wind_mps,
      .start_soc_offset = -2.0 * start_soc_sigma};
}

Predictor::Predictor(PowerModel power, BatteryParams battery)
    : power_(std::move(power)), battery_params_(std::move(battery)), battery_(battery_params_) {}

double Predictor::segment_power_w(const Segment& segment, const Perturbation& perturbation) const {
  if (std::isfinite(segment.power_w))
    return std::max(segment.power_w, 0.0) * perturbation.power.hover_factor;
  double airspeed = airspeed_mps(segment);
  if (perturbation.wind_mps > 0.0) {
    // The worst wind of that strength is a pure headwind: |V_g + w| <= V_g + |w|.
    const double wind =
        std::max(perturbation.wind_mps, std::hypot(segment.headwind_mps, segment.crosswind_mps));
    airspeed = std::abs(segment.ground_speed_mps) + wind;
  }
  return power_.power_w(airspeed, segment.climb_mps, perturbation.power);
}

namespace {

// The battery's state at one SoC under one power.
struct Point {
  double soc = 0.0;
  bool solved = false;
  double current_a = 0.0;
  double voltage_v = 0.0;
};

class Run {
 public:
  Run(const Battery& battery, BatteryFactors factors, const Limits& limits, double power_w)
      : battery_(battery), factors_(factors), limits_(limits), power_w_(power_w) {}

  Point at(double soc) const {
    Point p{.soc = soc};
    if (auto i = battery_.current_a(soc, power_w_, factors_)) {
      p.solved = true;
      p.current_a = *i;
      p.voltage_v = battery_.loaded_voltage_v(soc, *i, factors_);
    } else {
      // At the edge of solvability the pack gives its maximum power at V_oc / 2.
      p.voltage_v = 0.5 * battery_.ocv_v(soc);
      p.current_a = p.voltage_v > 0.0 ? power_w_ / p.voltage_v : 0.0;
    }
    return p;
  }

  // Whether an event's condition holds at this point (each is monotone: once true while the
  // SoC falls at constant power, it stays true).
  bool holds(EventKind kind, const Point& p) const {
    switch (kind) {
      case EventKind::reserve: return p.soc < limits_.reserve_soc_fraction;
      case EventKind::voltage_cutoff: return !p.solved || p.voltage_v < limits_.min_voltage_v;
      case EventKind::current_limit: return !p.solved || p.current_a > limits_.max_current_a;
      case EventKind::no_solution: return !p.solved;
      case EventKind::depleted: return p.soc <= 0.0;
    }
    return false;
  }

  // The largest SoC in [lo, hi] where `kind` holds, given it holds at lo and not at hi.
  double boundary(EventKind kind, double lo, double hi) const {
    for (int i = 0; i < kBisectionSteps; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (holds(kind, at(mid)))
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  }

  double rate(const Point& p) const {
    return battery_.soc_rate_per_s(power_w_, p.current_a, factors_);
  }

 private:
  const Battery& battery_;
  BatteryFactors factors_;
  const Limits& limits_;
  double power_w_;
};

}  // namespace

Prediction Predictor::predict(std::span<const Segment> segments, double start_soc_fraction,
                              const Limits& limits, const Perturbation& perturbation,
                              const PredictOptions& options, std::vector<Sample>* trace) const {
  Prediction out;
  const BatteryFactors factors = perturbation.battery;
  const bool exact = battery_.form() == BatteryForm::parametric;
  const double max_step_s = options.max_step_s > 0.0 ? options.max_step_s : 10.0;
  const double sample_dt_s = options.sample_dt_s > 0.0 ? options.sample_dt_s : 1.0;

  double soc = std::clamp(start_soc_fraction + perturbation.start_soc_offset, 0.0, 1.0);
  out.start_soc_fraction = soc;
  double t_s = 0.0;
  bool stopped = false;

  auto record = [&](EventKind kind, double when_s, std::size_t segment, const Point& p) {
    auto& slot = out.events[static_cast<std::size_t>(kind)];
    if (slot) return;
    slot = Event{kind, when_s, segment, p.soc, p.voltage_v, p.current_a};
    if (!out.first_event || when_s < out.first_event->t_s) out.first_event = slot;
  };
  auto note_extremes = [&](const Point& p) {
    out.min_voltage_v = std::min(out.min_voltage_v, p.voltage_v);
    out.max_current_a = std::max(out.max_current_a, p.current_a);
  };
  auto sample = [&](double when_s, const Point& p, double power_w) {
    if (trace) trace->push_back({when_s, p.soc, p.voltage_v, p.current_a, power_w});
  };

  constexpr std::array<EventKind, kEventKindCount> kKinds = {
      EventKind::reserve, EventKind::voltage_cutoff, EventKind::current_limit,
      EventKind::no_solution, EventKind::depleted};

  double power_w = 0.0;
  Point last{};
  for (std::size_t index = 0; index < segments.size() && !stopped; ++index) {
    const Segment& segment = segments[index];
    const double duration_s =
        std::isfinite(segment.duration_s) ? std::max(segment.duration_s, 0.0) : 0.0;
    power_w = segment_power_w(segment, perturbation);
    const Run run(battery_, factors, limits, power_w);
    Point a = run.at(soc);
    if (index == 0 || trace) sample(t_s, a, power_w);
    note_extremes(a);
    for (EventKind kind : kKinds)
      if (run.holds(kind, a)) record(kind, t_s, index, a);
    if (!a.solved) {
      stopped = true;
      last = a;
      break;
    }
    const double end_s = t_s + duration_s;
    double next_sample_s = trace ? (std::floor(t_s / sample_dt_s) + 1.0) * sample_dt_s : end_s;
    double h_try = max_step_s;
    while (t_s < end_s && !stopped) {
      double target_s = exact ? end_s : std::min(end_s, t_s + h_try);
      if (trace) target_s = std::min(target_s, next_sample_s);
      double h = target_s - t_s;
      if (h <= 0.0) {
        next_sample_s += sample_dt_s;
        continue;
      }
      // Advance the SoC over h: exact for the parametric form (constant rate), RK4 for cells.
      double soc_b = 0.0;
      if (exact) {
        soc_b = soc + run.rate(a) * h;
      } else {
        const Point k1p = a;
        const double k1 = run.rate(k1p);
        const Point k2p = run.at(std::max(soc + 0.5 * h * k1, 0.0));
        const double k2 = run.rate(k2p);
        const Point k3p = run.at(std::max(soc + 0.5 * h * k2, 0.0));
        const double k3 = run.rate(k3p);
        const Point k4p = run.at(std::max(soc + h * k3, 0.0));
        const double k4 = run.rate(k4p);
        if (!k2p.solved || !k3p.solved || !k4p.solved) {
          // Too close to the no-solution boundary for this step: shorten it.
          if (h > kMinStepS) {
            h_try = 0.5 * h;
            continue;
          }
          soc_b = soc + k1 * h;
        } else {
          soc_b = soc + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
        }
      }
      soc_b = std::min(soc_b, soc);
      const double raw_b = soc_b;  // unclamped, for the time of a crossing
      if (soc_b < 0.0) soc_b = 0.0;
      Point b = run.at(soc_b);
      // Events inside the step: find the SoC of each crossing, then its time (linear in the
      // step: exact for the parametric form).
      double stop_s = target_s;
      Point stop_point = b;
      for (EventKind kind : kKinds) {
        if (out.events[static_cast<std::size_t>(kind)] || !run.holds(kind, b)) continue;
        const double soc_x = kind == EventKind::depleted ? 0.0 : run.boundary(kind, soc_b, soc);
        const double w = soc > raw_b ? (soc - soc_x) / (soc - raw_b) : 1.0;
        const double when_s = t_s + std::clamp(w, 0.0, 1.0) * h;
        const Point x = run.at(soc_x);
        record(kind, when_s, index, x);
        if (kind == EventKind::no_solution) {
          stopped = true;
          stop_s = when_s;
          stop_point = x;
        }
      }
      out.energy_j += power_w * (stop_s - t_s);
      t_s = stop_s;
      soc = stop_point.soc;
      a = stop_point;
      note_extremes(a);
      if (trace && (t_s >= next_sample_s || t_s >= end_s || stopped)) {
        sample(t_s, a, power_w);
        if (t_s >= next_sample_s) next_sample_s += sample_dt_s;
      }
      h_try = max_step_s;
    }
    last = a;
  }
  if (segments.empty()) last = Run(battery_, factors, limits, 0.0).at(soc);
  out.completed = !stopped;
  out.end_t_s = t_s;
  out.end_soc_fraction = soc;
  out.end_voltage_v = last.voltage_v;
  if (!std::isfinite(out.min_voltage_v)) out.min_voltage_v = last.voltage_v;
  const double energy = battery_.energy_j(factors);
  const double hover_w = power_.hover_power_w() * perturbation.power.hover_factor;
  out.remaining_hover_s =
      hover_w > 0.0 ? std::max(soc - limits.reserve_soc_fraction, 0.0) * energy / hover_w : 0.0;
  const double allowance_soc = energy > 0.0 ? limits.hover_allowance_s * hover_w / energy : 0.0;
  out.touchdown_margin_soc = soc - limits.touchdown_reserve_soc_fraction - allowance_soc;
  return out;
}

PredictionPair predict_pair(const Predictor& predictor, std::span<const Segment> segments,
                            double start_soc_fraction, const Limits& nominal_limits,
                            const Limits& pessimistic_limits, const Uncertainty& uncertainty,
                            const PredictOptions& options) {
  return PredictionPair{
      predictor.predict(segments, start_soc_fraction, nominal_limits, {}, options),
      predictor.predict(segments, start_soc_fraction, pessimistic_limits, uncertainty.corner(),
                        options)};
}

}  // namespace haven::prognostics
