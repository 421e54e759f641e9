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

  // The longest SoC step over which the rate changes by at most kMaxRateChange: with
  // I = 2P / (u + w), w = sqrt(u^2 - 4 R P), u = V_oc, one has d ln I / du = -1 / w exactly, so
  // d ln |rate| / dSoC = k m / w (Peukert exponent k, piece slope m), largest at the piece's
  // low end (at the current point when the pack collapses inside the piece).
  double max_step_soc(double lo, double hi, const Point& lo_point, bool at_top = false) const {
    if (!(hi > lo)) return kMaxStepSoc;
    const double u_lo = battery_.ocv_v(lo), u_hi = battery_.ocv_v(hi);
    const double slope = (u_hi - u_lo) / (hi - lo);
    if (!(slope > 0.0)) return kMaxStepSoc;
    const double c = 4.0 * battery_.resistance_ohm(factors_) * std::max(power_w_, 0.0);
    const double u = lo_point.solved && !at_top ? u_lo : u_hi;
    const double w = std::sqrt(std::max(u * u - c, 0.0));
    const double k = std::max(battery_.peukert_exponent(), 1.0);
    // Near the collapse (w << u) the log-derivative itself changes fast: also keep the change
    // of w, u m dSoC / w, within the same fraction of w.
    return std::min({kMaxStepSoc, kMaxRateChange * w / (k * slope),
                     kMaxRateChange * w * w / (std::max(u, 1e-300) * slope)});
  }

  // Time to fall from SoC `hi` to `lo` (lo <= hi, both in one OCV piece, where the pack still
  // delivers the power), s: the integral of dt/dSoC = -1 / rate by 3-point Gauss-Legendre.
  // dt/dSoC is smooth in SoC inside a piece except near the collapse, where the current has a
  // square-root singularity in V_oc; there the integral is taken over w = sqrt(V_oc^2 - 4 R P),
  // in which it is smooth.
  double time_between(double lo, double hi) const {
    if (!(hi > lo)) return 0.0;
    constexpr double kNode = 0.7745966692414834;  // sqrt(3/5)
    constexpr double kW0 = 8.0 / 9.0, kW1 = 5.0 / 9.0;
    // Composite: as many panels as RK4 steps would take over [lo, hi], so that each panel's
    // integrand changes by at most kMaxRateChange (then 3-point Gauss is good to ~1e-10).
    auto gauss = [&](double a, double b, std::size_t panels, auto&& f) {
      const double width = (b - a) / static_cast<double>(panels);
      double sum = 0.0;
      for (std::size_t k = 0; k < panels; ++k) {
        const double mid = a + (static_cast<double>(k) + 0.5) * width, half = 0.5 * width;
        sum += half * (kW0 * f(mid) + kW1 * (f(mid - kNode * half) + f(mid + kNode * half)));
      }
      return sum;
    };
    auto panels_for = [&](double step_soc) {
      return static_cast<std::size_t>(std::clamp(std::ceil((hi - lo) / step_soc), 1.0, 64.0));
    };
    const double u_lo = battery_.ocv_v(lo), u_hi = battery_.ocv_v(hi);
    const double c = 4.0 * battery_.resistance_ohm(factors_) * std::max(power_w_, 0.0);
    const double slope = (u_hi - u_lo) / (hi - lo);
    const double d_lo = u_lo * u_lo - c;
    if (slope > 0.0 && c > 0.0 && d_lo < 0.1 * u_lo * u_lo) {
      const double w_lo = std::sqrt(std::max(d_lo, 0.0));
      const double w_hi = std::sqrt(std::max(u_hi * u_hi - c, 0.0));
      // In w the integrand is smooth down to w = 0; its variation is that at the top.
      Point top = at(hi);
      const std::size_t panels = panels_for(max_step_soc(lo, hi, top, /*at_top=*/true));
      return gauss(w_lo, w_hi, panels, [&](double w) {
        const double u = std::sqrt(w * w + c);
        const double i = 2.0 * std::max(power_w_, 0.0) / (u + w);
        const double r = battery_.soc_rate_per_s(power_w_, i, factors_);
        return r < 0.0 ? w / (u * slope) / -r : 0.0;  // dSoC/dw / |dSoC/dt|
      });
    }
    const std::size_t panels = panels_for(max_step_soc(lo, hi, at(lo)));
    return gauss(lo, hi, panels, [&](double soc) {
      const double r = rate(at(soc));
      return r < 0.0 ? 1.0 / -r : 0.0;
    });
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
        // Within one OCV piece only: the floor is the breakpoint below, or the SoC at which the
        // pack collapses when that comes first.
        const double k1 = run.rate(a);
        double floor_soc = battery_.ocv_floor_soc(soc);
        const Point floor_point = run.at(floor_soc);
        const bool collapses = !floor_point.solved;
        if (collapses)
          floor_soc = std::clamp(run.threshold_soc(EventKind::no_solution), floor_soc, soc);
        bool reaches = false;
        if (soc > 0.0 && k1 < 0.0) {
          // |dSoC/dt| grows as the SoC falls, so gap / |rate at the floor| is a lower bound of
          // the time to the floor: most steps need no quadrature to know they stay inside.
          const double gap = soc - floor_soc;
          if (collapses || h * -run.rate(floor_point) >= gap) {
            const double reach_s = run.time_between(floor_soc, soc);
            if (reach_s <= h) {
              reaches = true;
              h = reach_s;
              target_s = t_s + h;
              soc_b = floor_soc;
              if (collapses) {
                // Just past the threshold (what `at` gives below it), so the events hold here.
                Point x{.soc = floor_soc};
                x.voltage_v = 0.5 * battery_.ocv_v(floor_soc);
                x.current_a = x.voltage_v > 0.0 ? power_w / x.voltage_v : 0.0;
                collapse_point = x;
              }
            }
          }
        }
        if (!reaches) {
          if (k1 < 0.0) h = std::min(h, run.max_step_soc(floor_soc, soc, floor_point) / -k1);
          target_s = t_s + h;
          if (auto next = rk4_step(k1, floor_soc, soc)) {
            soc_b = *next;
          } else if (h > kMinStepS) {
            h_try = 0.5 * h;
            continue;
          } else {
            soc_b = soc + k1 * h;
          }
          soc_b = std::max(soc_b, floor_soc);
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
      Point b = collapse_point ? *collapse_point : run.at(soc_b);
      // Events inside the step: find the SoC of each crossing, then its time (linear in the
      // step: exact for the parametric form; piecewise: closed-form SoC, time by quadrature).
      double stop_s = target_s;
      Point stop_point = b;
      for (EventKind kind : kKinds) {
        if (out.events[static_cast<std::size_t>(kind)] || !run.holds(kind, b)) continue;
        double soc_x = 0.0, when_s = 0.0;
        if (piecewise) {
          soc_x = std::clamp(run.threshold_soc(kind), soc_b, soc);
          when_s = t_s + std::clamp(run.time_between(soc_x, soc), 0.0, h);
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
