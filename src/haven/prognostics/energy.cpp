#include "haven/prognostics/energy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace haven::prognostics {

namespace {
constexpr double kSecondsPerHour = 3600.0;
// The state of charge is a fraction; bisection to 1e-12 of it is far below any event's meaning.
constexpr int kBisectionSteps = 48;
// The cell form's RK4 step is halved near the no-solution boundary down to this, then it stops.
constexpr double kMinStepS = 1e-3;
// The piecewise cell integration's longest step, in SoC: the rate changes by a few per cent at
// most over it, so one RK4 step is accurate to ~1e-10.
constexpr double kMaxStepSoc = 0.05;
// ... and over which |dSoC/dt| changes by at most this fraction (near the collapse and on steep
// pieces at high C-rates the SoC cap alone let RK4 drift by 1e-5).
constexpr double kMaxRateChange = 0.05;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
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
  const double p = peukert_exponent_ - 1.0;
  for (std::size_t n = 1; n < peukert_series_.size(); ++n)
    peukert_series_[n] =
        peukert_series_[n - 1] * (p - static_cast<double>(n - 1)) / static_cast<double>(n);
  if (ocv_.size() < 2) return;
  pieces_.reserve(ocv_.size() - 1);
  for (std::size_t i = 0; i + 1 < ocv_.size(); ++i) {
    const double ds = ocv_[i + 1].soc_fraction - ocv_[i].soc_fraction;
    const double dv = ocv_[i + 1].voltage_v - ocv_[i].voltage_v;
    pieces_.push_back({ocv_[i].soc_fraction, ocv_[i].voltage_v, ds > 0.0 ? dv / ds : 0.0});
  }
  const double span = ocv_.back().soc_fraction - ocv_.front().soc_fraction;
  if (!(span > 0.0)) return;
  const std::size_t cells = 8 * pieces_.size();
  grid_scale_ = static_cast<double>(cells) / span;
  grid_.resize(cells);
  std::uint32_t piece = 0;
  for (std::size_t j = 0; j < cells; ++j) {
    const double left = ocv_.front().soc_fraction + static_cast<double>(j) / grid_scale_;
    while (piece + 1 < pieces_.size() && left >= pieces_[piece + 1].soc0) ++piece;
    grid_[j] = piece;
  }
}

std::size_t Battery::piece_index(double s) const {
  // The grid cell's piece starts at or before its left edge; walk up (rarely more than one step)
  // and, against rounding of the edge, down.
  const double x = (s - ocv_.front().soc_fraction) * grid_scale_;
  std::size_t i = grid_[std::min(grid_.size() - 1, static_cast<std::size_t>(std::max(x, 0.0)))];
  while (i + 1 < pieces_.size() && s >= pieces_[i + 1].soc0) ++i;
  while (i > 0 && s < pieces_[i].soc0) --i;
  return i;
}

double Battery::ocv_v(double soc_fraction) const {
  const double s = std::clamp(soc_fraction, 0.0, 1.0);
  if (form_ == BatteryForm::parametric)
    return p_.v_l_v - std::exp(log_lambda_gamma_ * s) - p_.mu_v * std::exp(-p_.beta * std::sqrt(s));
  if (ocv_.empty()) return 0.0;
  if (s <= ocv_.front().soc_fraction) return ocv_.front().voltage_v;
  if (s >= ocv_.back().soc_fraction || grid_.empty()) return ocv_.back().voltage_v;
  const OcvPiece& piece = pieces_[piece_index(s)];
  return piece.v0 + piece.slope * (s - piece.soc0);
}

double Battery::ocv_floor_soc(double soc_fraction) const {
  if (form_ == BatteryForm::parametric || ocv_.empty() || !(soc_fraction > 0.0)) return 0.0;
  const double s = std::min(soc_fraction, 1.0);
  if (s <= ocv_.front().soc_fraction) return 0.0;
  if (s > ocv_.back().soc_fraction) return ocv_.back().soc_fraction;
  if (grid_.empty()) return ocv_.front().soc_fraction > 0.0 ? ocv_.front().soc_fraction : 0.0;
  // The piece holding s (the last one for s at the top of the table); its start, unless s is
  // that very breakpoint, then the start of the piece below.
  const std::size_t i = s >= ocv_.back().soc_fraction ? pieces_.size() - 1 : piece_index(s);
  if (pieces_[i].soc0 < s) return std::max(pieces_[i].soc0, 0.0);
  return i > 0 ? std::max(pieces_[i - 1].soc0, 0.0) : 0.0;
}

double Battery::soc_at_ocv(double voltage_v) const {
  if (form_ == BatteryForm::parametric) {
    if (ocv_v(0.0) >= voltage_v) return 0.0;
    if (ocv_v(1.0) < voltage_v) return std::numeric_limits<double>::infinity();
    double lo = 0.0, hi = 1.0;  // ocv(lo) < v <= ocv(hi); V_oc is increasing in SoC
    while (hi - lo > 1e-15) {
      const double mid = 0.5 * (lo + hi);
      (ocv_v(mid) >= voltage_v ? hi : lo) = mid;
    }
    return hi;
  }
  if (ocv_.empty() || ocv_.front().voltage_v >= voltage_v) return 0.0;
  if (ocv_.back().voltage_v < voltage_v) return std::numeric_limits<double>::infinity();
  // The first table point at or above the voltage; the crossing is on the piece before it.
  const auto it = std::lower_bound(ocv_.begin(), ocv_.end(), voltage_v,
                                   [](const OcvPoint& p, double v) { return p.voltage_v < v; });
  const std::size_t k = static_cast<std::size_t>(it - ocv_.begin());  // >= 1
  const OcvPiece& piece = pieces_[k - 1];
  const double soc =
      piece.slope > 0.0 ? piece.soc0 + (voltage_v - piece.v0) / piece.slope : ocv_[k].soc_fraction;
  return std::clamp(soc, piece.soc0, ocv_[k].soc_fraction);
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

  // The SoC at which `kind` starts to hold as the SoC falls: every event is a threshold on the
  // open-circuit voltage, and V_oc is monotone in SoC, so this is the OCV table inverted.
  // With R P = c / 4: the pack delivers P while V_oc >= 2 sqrt(R P); the loaded voltage is
  // V = (V_oc + sqrt(V_oc^2 - 4 R P)) / 2, so V < V_min iff V_oc < V_min + R P / V_min (when
  // V_min > sqrt(R P), else only at the collapse); the current is P / V, so I > I_max iff
  // V_oc < P / I_max + R I_max (when I_max < sqrt(P / R), else only at the collapse).
  double threshold_soc(EventKind kind) const {
    if (kind == EventKind::reserve) return limits_.reserve_soc_fraction;
    if (kind == EventKind::depleted) return 0.0;
    const double r = battery_.resistance_ohm(factors_);
    const double p = std::max(power_w_, 0.0);
    const double rp = r * p;
    const double collapse_v = 2.0 * std::sqrt(rp);
    double v = collapse_v;
    if (kind == EventKind::voltage_cutoff) {
      const double v_min = limits_.min_voltage_v;
      if (v_min > 0.0 && v_min * v_min > rp) v = v_min + rp / v_min;
    } else if (kind == EventKind::current_limit) {
      const double i_max = limits_.max_current_a;
      if (i_max > 0.0 && std::isfinite(i_max) && r * i_max * i_max < p) v = p / i_max + r * i_max;
    }
    return battery_.soc_at_ocv(v);
  }

 private:
  const Battery& battery_;
  BatteryFactors factors_;
  const Limits& limits_;
  double power_w_;
};

// x^p for x = 1 + delta near 1. Along one segment the current changes by a few per cent at
// most, so Peukert's (I / I_ref)^(k - 1) is carried from a known state by the binomial series
// sum C(p, n) delta^n: its coefficients are computed once per prediction, and Horner runs up to
// the degree n whose first omitted term |C(p, n+1)| |delta|^(n+1) is below 1e-16 (the terms
// fall by |delta| < 1/64 each, so that is the relative error): degree 3 to 5 for the usual
// |delta| ~ 1e-4 ... 3e-3 of an RK4 stage; beyond the cap of 1/64 pow is as fast.
class NearOnePower {
 public:
  // `series`: the binomial coefficients C(exponent, n) (Battery::peukert_series_), copied so
  // that the evaluations below read them from the stack.
  NearOnePower(double exponent, const std::array<double, 10>& series) : p_(exponent), c_(series) {}
  double operator()(double x) const { return evaluate(x, degree_for(x - 1.0)); }
  // The degree of the series good to 1e-16 for every |delta| <= delta_bound; -1: use pow.
  int degree_for(double delta_bound) const {
    if (p_ == 0.0) return 0;
    const double d = std::abs(delta_bound);
    if (!(d < 1.0 / 64.0) || std::abs(p_) > 1.0) return -1;
    double d_power = d;  // d^(n+1)
    for (std::size_t n = 0; n + 1 < c_.size(); ++n, d_power *= d)
      if (std::abs(c_[n + 1]) * d_power <= 1e-16) return static_cast<int>(n);
    return static_cast<int>(c_.size()) - 1;
  }
  double evaluate(double x, int degree) const {
    if (degree < 0) return std::pow(x, p_);
    const double delta = x - 1.0;
    double sum = c_[static_cast<std::size_t>(degree)];
    for (int n = degree - 1; n >= 0; --n) sum = sum * delta + c_[static_cast<std::size_t>(n)];
    return sum;
  }

 private:
  double p_;
  std::array<double, 10> c_;
};

// expm1(z) / z, 1 at z = 0 (accurate for small z, where the closed forms below need it).
double expm1_over(double z) { return z == 0.0 ? 1.0 : std::expm1(z) / z; }
// log1p(x) / x, 1 at x = 0.
double log1p_over(double x) { return x == 0.0 ? 1.0 : std::log1p(x) / x; }

// The straight OCV piece a discharge from some SoC falls through: V_oc = u_lo + slope (SoC - lo)
// for SoC in [lo, that SoC] (flat below the table's first point and above its last).
struct OcvLine {
  double lo_soc = 0.0;
  double u_lo_v = 0.0;
  double slope_v = 0.0;  // V per unit of SoC, >= 0
  double ocv_v(double soc) const { return u_lo_v + slope_v * (soc - lo_soc); }
};

// The cell pack delivering one constant power P > 0 down one OCV line (CellIntegration::
// piecewise). With u = V_oc, c = 4 R P and w = sqrt(u^2 - c): I = 2P / (u + w), and the SoC falls
// at speed I (I / I_ref)^(k-1) / Q. Since u = P / I + R I, the time is a closed form in I:
//   dt/dI = (Q I_ref^(k-1) / m) (P I^(-2-k) - R I^(-k))            (m the line's slope)
//   t_b - t_a = (I_a / (speed_a m)) [P / I_a^2 G(-1-k, L) - R G(1-k, L)],  L = ln(I_b / I_a),
// G(e, L) = (e^(eL) - 1) / e. Written with I_b - I_a = m D (D from the SoC gap without
// cancellation) it stays exact as m -> 0 (a flat piece: t = gap / speed).
class CellDischarge {
 public:
  struct State {
    double soc = 0.0;
    double u_v = 0.0;          // open-circuit voltage
    double w_v = 0.0;          // sqrt(u^2 - 4 R P); 0 at the collapse
    double current_a = 0.0;    // +infinity only where u = 0 with R = 0
    double speed_per_s = 0.0;  // |dSoC/dt|
  };

  // `peukert` is x^(k-1) near x = 1 (the pack's Peukert exponent k).
  CellDischarge(double power_w, double resistance_ohm, double charge_c, double peukert_exponent,
                double reference_a, const NearOnePower& peukert)
      : p_w_(power_w),
        r_ohm_(resistance_ohm),
        c_(4.0 * resistance_ohm * power_w),
        q_c_(charge_c),
        k_(peukert_exponent),
        i_ref_a_(reference_a),
        peukert_(peukert) {}

  double collapse_v() const { return std::sqrt(c_); }

  // The state at `soc` on `line`; its speed carried from `ref` (any state: the speed depends on
  // the current only), or by pow without one.
  State at(const OcvLine& line, double soc, const State* ref, bool with_speed = true) const {
    State s{.soc = soc, .u_v = line.ocv_v(soc)};
    s.w_v = std::sqrt(std::max(s.u_v * s.u_v - c_, 0.0));
    s.current_a = s.u_v + s.w_v > 0.0 ? 2.0 * p_w_ / (s.u_v + s.w_v) : kInfinity;
    if (with_speed) s.speed_per_s = speed(s.current_a, ref);
    return s;
  }
  // The state exactly at the collapse (w = 0) at `soc` (without its speed).
  State collapse_at(double soc) const {
    State s{.soc = soc, .u_v = collapse_v()};
    s.current_a = s.u_v > 0.0 ? 2.0 * p_w_ / s.u_v : kInfinity;
    return s;
  }
  // The speed at `soc` on `line` for an RK4 stage from `top` (a state of this segment): the
  // ratio of currents I / I_top = (u_top + w_top) / (u + w) with one division, its power by the
  // series of `degree` (NearOnePower::degree_for a bound of the ratio over the step).
  double stage_speed(const OcvLine& line, double soc, const State& top, int degree) const {
    const double u = line.ocv_v(soc);
    const double w = std::sqrt(std::max(u * u - c_, 0.0));
    const double x = (top.u_v + top.w_v) / (u + w);
    return top.speed_per_s * x * peukert_.evaluate(x, degree);
  }
  // The SoC drop over `h` seconds from `top` on `line` (slope m > 0) by the Taylor series of
  // the drop sigma(t), whose derivatives follow from the top state alone: with v the speed,
  // g = d ln v / d sigma = k m / w, g' = k m^2 u / w^3, g'' = k m^3 (3 u^2 / w^5 - 1 / w^3),
  // g''' = k m^4 (15 u^3 / w^7 - 9 u / w^5), sigma^(n) = v^n P_n with P_1 = 1,
  // P_(n+1) = n g P_n + dP_n / dsigma. In tau = v h, q = m tau / w, r = u / w:
  //   sigma / tau = 1 + A1 / 2 + A2 / 6 + A3 / 24 + A4 / 120,   A1 = k q,
  //   A2 = q^2 (2 k^2 + k r),   A3 = q^3 (6 k^3 + 7 k^2 r + k (3 r^2 - 1)),
  //   A4 = q^4 (24 k^4 + 46 k^3 r + 11 k^2 (3 r^2 - 1) + 7 k^2 r^2 + k (15 r^3 - 9 r)).
  // Against the exact solution (40-digit quadrature, k in [1, 2], u / w up to 10) its error is
  // below 0.08 tau e^5 with e = q (k + r); accepted when tau e^5 <= 1e-12, i.e. an error under
  // 1e-13 of SoC (a typical leg has e ~ 5e-3), else nullopt (RK4 or the closed form then). No
  // square root and one division: a fraction of an RK4 step's cost.
  std::optional<double> taylor_drop(const OcvLine& line, const State& top, double h) const {
    if (!(top.w_v > 0.0) || !(line.slope_v > 0.0)) return std::nullopt;
    const double inv_w = 1.0 / top.w_v;
    const double tau = h * top.speed_per_s;
    const double q = line.slope_v * tau * inv_w, r = top.u_v * inv_w, k = k_;
    const double e = q * (k + r), e2 = e * e;
    if (!(tau * e2 * e2 * e <= 1e-12)) return std::nullopt;
    const double k2 = k * k, r2 = r * r;
    const double a1 = k;
    const double a2 = 2.0 * k2 + k * r;
    const double a3 = 6.0 * k2 * k + 7.0 * k2 * r + k * (3.0 * r2 - 1.0);
    const double a4 = 24.0 * k2 * k2 + 46.0 * k2 * k * r + 11.0 * k2 * (3.0 * r2 - 1.0) +
                      7.0 * k2 * r2 + k * r * (15.0 * r2 - 9.0);
    return tau * (1.0 + q * (a1 / 2.0 + q * (a2 / 6.0 + q * (a3 / 24.0 + q * a4 / 120.0))));
  }
  // An upper bound of the speed at `current_a` >= ref's current: (1 + delta)^p <= 1 + p delta
  // for p = k - 1 in [0, 1] (Bernoulli), cheaper than the series where a bound will do.
  double speed_bound(double current_a, const State& ref) const {
    if (!(q_c_ > 0.0) || !(current_a > 0.0)) return 0.0;
    if (!std::isfinite(current_a) || !(ref.current_a > 0.0)) return kInfinity;
    const double x = current_a / ref.current_a, p = k_ - 1.0;
    return ref.speed_per_s * x * (p >= 0.0 && p <= 1.0 ? 1.0 + p * (x - 1.0) : std::pow(x, p));
  }

  double speed(double current_a, const State* ref) const {
    if (!(q_c_ > 0.0) || !(current_a > 0.0)) return 0.0;
    if (!std::isfinite(current_a)) return kInfinity;
    if (ref && ref->current_a > 0.0 && std::isfinite(ref->current_a) && ref->speed_per_s > 0.0) {
      const double x = current_a / ref->current_a;
      return ref->speed_per_s * x * peukert_(x);
    }
    return current_a * std::pow(current_a / i_ref_a_, k_ - 1.0) / q_c_;
  }

  // Time to fall from `hi` to `lo` (lo.soc <= hi.soc, both on `line`), s; closed form.
  double time_between(const OcvLine& line, const State& hi, const State& lo) const {
    const double gap = hi.soc - lo.soc;
    if (!(gap > 0.0)) return 0.0;
    if (!(hi.speed_per_s > 0.0)) return kInfinity;
    const double m = line.slope_v;
    if (!std::isfinite(lo.current_a)) {
      // Down to u = 0 with R = 0 (I -> infinity): the limit L -> infinity of the G form.
      return hi.current_a / (hi.speed_per_s * m) * p_w_ /
             (hi.current_a * hi.current_a * (1.0 + k_));
    }
    // D = (I_lo - I_hi) / m from the two states: I = 2P / (u + w) and
    // w_hi - w_lo = (u_hi - u_lo)(u_hi + u_lo) / (w_hi + w_lo).
    const double w_sum = hi.w_v + lo.w_v;
    const double d = 2.0 * p_w_ * gap * (1.0 + (w_sum > 0.0 ? (hi.u_v + lo.u_v) / w_sum : 0.0)) /
                     ((hi.u_v + hi.w_v) * (lo.u_v + lo.w_v));
    const double x = m * d / hi.current_a;  // (I_lo - I_hi) / I_hi >= 0
    const double l = std::log1p(x);
    if (x > 0.5) {
      // Far from m -> 0: the G form as written (no cancellation to fear).
      const double g1 = std::expm1(-(1.0 + k_) * l) / -(1.0 + k_);
      const double g2 = k_ == 1.0 ? l : std::expm1((1.0 - k_) * l) / (1.0 - k_);
      const double bracket = p_w_ / (hi.current_a * hi.current_a) * g1 - r_ohm_ * g2;
      return std::max(hi.current_a / (hi.speed_per_s * m) * bracket, 0.0);
    }
    // G(e, L) / m = L/m expm1(eL)/(eL), L/m = log1p(x)/x * D / I_hi; and
    // P / I^2 - R = w (u + w) / 2P exactly (no cancellation near the collapse).
    const double h1 = expm1_over(-(1.0 + k_) * l);
    const double h2 = k_ == 1.0 ? 1.0 : expm1_over((1.0 - k_) * l);
    const double bracket = hi.w_v * (hi.u_v + hi.w_v) / (2.0 * p_w_) * h1 + r_ohm_ * (h1 - h2);
    return std::max(d / hi.speed_per_s * log1p_over(x) * bracket, 0.0);
  }

  // The SoC on `line` reached `h` seconds after `from`, given that reaching `floor` takes
  // `floor_s` > h: the root of time_between(from, s) = h, by Newton (dt/dSoC = -1 / speed)
  // kept inside a shrinking bracket; used where one RK4 step would not be accurate enough
  // (long spans of a piece, near the collapse).
  double soc_after(const OcvLine& line, const State& from, const State& floor, double h) const {
    double lo = floor.soc, hi = from.soc;  // time(lo) > h >= time(hi)
    double s = std::clamp(from.soc - h * from.speed_per_s, lo, hi);
    for (int i = 0; i < 100 && hi - lo > 1e-15; ++i) {
      const State x = at(line, s, &from);
      const double f = time_between(line, from, x) - h;  // decreasing in s
      if (std::abs(f) <= 1e-12 * (1.0 + h)) return s;
      (f > 0.0 ? lo : hi) = s;
      double next = s + f * x.speed_per_s;
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      s = next;
    }
    return s;
  }

  double power_w() const { return p_w_; }
  double peukert_exponent() const { return k_; }

 private:
  double p_w_;
  double r_ohm_;
  double c_;
  double q_c_;
  double k_;
  double i_ref_a_;
  const NearOnePower& peukert_;
};

}  // namespace

Prediction Predictor::predict(std::span<const Segment> segments, double start_soc_fraction,
                              const Limits& limits, const Perturbation& perturbation,
                              const PredictOptions& options, std::vector<Sample>* trace) const {
  Prediction out;
  const BatteryFactors factors = perturbation.battery;
  const bool exact = battery_.form() == BatteryForm::parametric;
  const bool piecewise = !exact && options.cell_integration == CellIntegration::piecewise;
  const double max_step_s = options.max_step_s > 0.0 ? options.max_step_s : 10.0;
  const double sample_dt_s = options.sample_dt_s > 0.0 ? options.sample_dt_s : 1.0;

  // A start charge that is not a number is taken as an empty pack (the conservative reading).
  const double start_soc = start_soc_fraction + perturbation.start_soc_offset;
  double soc = std::isnan(start_soc) ? 0.0 : std::clamp(start_soc, 0.0, 1.0);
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

  // The OCV line a discharge from `s` falls through (piecewise cell integration).
  const auto line_below = [this](double s) -> OcvLine {
    const std::vector<OcvPoint>& table = battery_.ocv_;
    if (table.empty() || battery_.grid_.empty()) return {0.0, battery_.ocv_v(s), 0.0};
    if (s <= table.front().soc_fraction) return {0.0, table.front().voltage_v, 0.0};
    if (s > table.back().soc_fraction)
      return {table.back().soc_fraction, table.back().voltage_v, 0.0};
    std::size_t i = battery_.piece_index(s);
    if (i > 0 && battery_.pieces_[i].soc0 >= s) --i;  // at a breakpoint: the piece below
    const Battery::OcvPiece& piece = battery_.pieces_[i];
    return {piece.soc0, piece.v0, piece.slope};
  };
  // A state whose speed the next is carried from (the speed depends on the current alone).
  CellDischarge::State ref{};
  bool have_ref = false;
  const NearOnePower peukert(battery_.peukert_exponent_ - 1.0, battery_.peukert_series_);

  double power_w = 0.0;
  Point last{};
  for (std::size_t index = 0; index < segments.size() && !stopped; ++index) {
    const Segment& segment = segments[index];
    const double duration_s =
        std::isfinite(segment.duration_s) ? std::max(segment.duration_s, 0.0) : 0.0;
    power_w = segment_power_w(segment, perturbation);
    const Run run(battery_, factors, limits, power_w);
    const CellDischarge cell(power_w, battery_.resistance_ohm(factors), battery_.charge_c(factors),
                             battery_.peukert_exponent_, battery_.peukert_reference_a_, peukert);
    // Piecewise: the OCV line under the SoC and the state there (`top`, valid while its SoC is
    // the current one); the segment's start point read off it, without a second table lookup.
    OcvLine line{};
    CellDischarge::State top{.soc = kInfinity};
    Point a{};
    if (piecewise && power_w > 0.0 && std::isfinite(power_w)) {
      line = line_below(soc);
      top = cell.at(line, soc, have_ref ? &ref : nullptr);
      ref = top;
      have_ref = true;
      if (top.u_v > 0.0 && top.u_v * top.u_v >= cell.collapse_v() * cell.collapse_v())
        a = Point{.soc = soc,
                  .solved = true,
                  .current_a = top.current_a,
                  .voltage_v = top.u_v - top.current_a * battery_.resistance_ohm(factors)};
      else
        a = run.at(soc);
    } else {
      a = run.at(soc);
    }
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
    const double h_full = piecewise ? kInfinity : max_step_s;
    double h_try = h_full;
    while (t_s < end_s && !stopped) {
      double target_s = exact ? end_s : std::min(end_s, t_s + h_try);
      if (trace) target_s = std::min(target_s, next_sample_s);
      double h = target_s - t_s;
      if (h <= 0.0) {
        next_sample_s += sample_dt_s;
        continue;
      }
      // Advance the SoC over h: exact for the parametric form (constant rate), RK4 for cells.
      // One classical RK4 step from `soc` (rate k1 there), the stages' SoC kept in [lo, hi];
      // nullopt when a stage has no solution (the caller shortens the step).
      const auto rk4_step = [&](double k1, double lo, double hi) -> std::optional<double> {
        const auto stage = [&](double x) { return run.at(std::clamp(x, lo, hi)); };
        const Point k2p = stage(soc + 0.5 * h * k1);
        const double k2 = run.rate(k2p);
        const Point k3p = stage(soc + 0.5 * h * k2);
        const double k3 = run.rate(k3p);
        const Point k4p = stage(soc + h * k3);
        const double k4 = run.rate(k4p);
        if (!k2p.solved || !k3p.solved || !k4p.solved) return std::nullopt;
        return soc + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
      };
      double soc_b = 0.0;
      std::optional<Point> collapse_point;  // piecewise: the step ends where the pack collapses
      if (exact) {
        soc_b = soc + run.rate(a) * h;
      } else if (piecewise) {
        // Within one OCV line only: the floor is the breakpoint below, or the SoC at which the
        // pack collapses when that comes first. The time to the floor and to every event is a
        // closed form (CellDischarge::time_between); inside the line one RK4 step when it is
        // accurate, else the closed form solved for the SoC.
        if (top.soc != soc) {
          line = line_below(soc);
          top = cell.at(line, soc, have_ref ? &ref : nullptr);
          ref = top;
          have_ref = true;
        }
        if (soc > 0.0 && top.speed_per_s > 0.0) {
          double floor_soc = line.lo_soc;
          const double u_lo = line.u_lo_v, collapse_v = cell.collapse_v();
          const bool collapses = u_lo < collapse_v || u_lo <= 0.0;
          if (collapses)
            floor_soc =
                line.slope_v > 0.0
                    ? std::clamp(line.lo_soc + (collapse_v - u_lo) / line.slope_v, line.lo_soc, soc)
                    : soc;
          const CellDischarge::State floor =
              collapses ? cell.collapse_at(floor_soc) : cell.at(line, floor_soc, nullptr, false);
          // The speed grows as the SoC falls, so gap / speed at the floor bounds the time to the
          // floor from below: most steps need no closed form to know they stay inside.
          const double floor_speed = cell.speed_bound(floor.current_a, top);
          const double gap = soc - floor_soc;
          double floor_s = -1.0;  // not computed
          if (h * floor_speed >= gap) floor_s = cell.time_between(line, top, floor);
          if (floor_s >= 0.0 && floor_s <= h) {
            h = floor_s;
            target_s = t_s + h;
            soc_b = floor_soc;
            if (collapses) {
              // Just past the threshold (what `at` gives below it), so the events hold here.
              Point x{.soc = floor_soc};
              x.voltage_v = 0.5 * cell.collapse_v();
              x.current_a = x.voltage_v > 0.0 ? power_w / x.voltage_v : 0.0;
              collapse_point = x;
            }
          } else if (line.slope_v == 0.0) {
            soc_b = soc - h * top.speed_per_s;  // constant current: exact
          } else {
            // One RK4 step is good to ~1e-12 of SoC while it spans at most kMaxStepSoc and the
            // speed changes by at most kMaxRateChange: d ln(speed)/dSoC = k m / w (exact, from
            // d ln I / du = -1 / w), largest at the floor; near the collapse w itself changes
            // fast, so u m dSoC / w is kept within the same fraction of w.
            const double k = std::max(cell.peukert_exponent(), 1.0);
            const double w_f = floor.w_v, u_f = std::max(floor.u_v, 1e-300);
            const double allowed_soc =
                std::min({kMaxStepSoc, kMaxRateChange * w_f / (k * line.slope_v),
                          kMaxRateChange * w_f * w_f / (u_f * line.slope_v)});
            if (const std::optional<double> drop = cell.taylor_drop(line, top, h)) {
              soc_b = soc - *drop;
            } else if (h * floor_speed <= allowed_soc) {
              // Every stage lies within h * floor_speed below, where the current is up by at
              // most e^(m dSoC / w_f) - 1 <= 1.03 m dSoC / w_f (m dSoC / w_f <= 0.05 here).
              const int degree =
                  peukert.degree_for(1.03 * line.slope_v * h * floor_speed / std::max(w_f, 1e-300));
              const auto stage = [&](double x) {
                return -cell.stage_speed(line, std::clamp(x, floor_soc, soc), top, degree);
              };
              const double k1 = -top.speed_per_s;
              const double k2 = stage(soc + 0.5 * h * k1);
              const double k3 = stage(soc + 0.5 * h * k2);
              const double k4 = stage(soc + h * k3);
              soc_b = soc + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
            } else {
              soc_b = cell.soc_after(line, top, floor, h);
            }
          }
          soc_b = std::max(soc_b, floor_soc);
        } else {
          soc_b = soc;  // empty (clamped at 0) or drawing nothing
        }
      } else {
        const double k1 = run.rate(a);
        if (auto next = rk4_step(k1, 0.0, std::numeric_limits<double>::infinity())) {
          soc_b = *next;
        } else if (h > kMinStepS) {
          // Too close to the no-solution boundary for this step: shorten it.
          h_try = 0.5 * h;
          continue;
        } else {
          soc_b = soc + k1 * h;
        }
      }
      soc_b = std::min(soc_b, soc);
      const double raw_b = soc_b;  // unclamped, for the time of a crossing
      if (soc_b < 0.0) soc_b = 0.0;
      Point b{};
      if (collapse_point) {
        b = *collapse_point;
      } else if (piecewise) {
        // On the line just integrated (no table lookup); below the collapse as `at` reads it.
        const CellDischarge::State s = cell.at(line, soc_b, nullptr, /*with_speed=*/false);
        b = s.u_v * s.u_v >= cell.collapse_v() * cell.collapse_v() && s.u_v > 0.0
                ? Point{.soc = soc_b,
                        .solved = true,
                        .current_a = s.current_a,
                        .voltage_v = s.u_v - s.current_a * battery_.resistance_ohm(factors)}
                : run.at(soc_b);
      } else {
        b = run.at(soc_b);
      }
      // Events inside the step: find the SoC of each crossing, then its time (linear in the
      // step: exact for the parametric form; piecewise: closed-form SoC, time by quadrature).
      double stop_s = target_s;
      Point stop_point = b;
      for (EventKind kind : kKinds) {
        if (out.events[static_cast<std::size_t>(kind)] || !run.holds(kind, b)) continue;
        double soc_x = 0.0, when_s = 0.0;
        if (piecewise) {
          soc_x = std::clamp(run.threshold_soc(kind), soc_b, soc);
          const CellDischarge::State x = soc_x == soc_b && collapse_point
                                             ? cell.collapse_at(soc_x)
                                             : cell.at(line, soc_x, &top);
          when_s = t_s + std::clamp(cell.time_between(line, top, x), 0.0, h);
        } else {
          soc_x = kind == EventKind::depleted ? 0.0 : run.boundary(kind, soc_b, soc);
          const double w = soc > raw_b ? (soc - soc_x) / (soc - raw_b) : 1.0;
          when_s = t_s + std::clamp(w, 0.0, 1.0) * h;
        }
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
      h_try = h_full;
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
