#pragma once
// Energy and battery prediction for the Decision Maker's forward prediction (prognostics.md;
// paper Section 5.2 "a simple, deterministic model").
//
// Contract
// - Power model: multirotor momentum theory. Hover P_h = T^1.5 / sqrt(2 rho A) / eta + P_av;
//   forward flight scales the rotor part by v_i/v_h where v_i solves
//   v_i^4 + V^2 v_i^2 - v_h^4 = 0, plus parasite drag 1/2 rho CdA V^3 / eta; climb adds
//   m g V_c / eta_climb; descent costs the same as level flight with the forward factor 1
//   (never less than hover: momentum theory fails in the vortex-ring range).
// - Wind: a segment holds its ground speed and duration (the timeline is the plan's); the wind
//   changes the airspeed, V_air = |V_ground + wind|, hence the power: energy = P(V_air) * d / V_g.
// - Battery: a Thevenin pack driven by power, either the published parametric open-circuit curve
//   (Sierra et al. 2019, energy bookkeeping SoC' = -P / E) or a pack of cells (series x
//   parallel, OCV table per cell, resistance, capacity, optional Peukert exponent; charge
//   bookkeeping SoC' = -I_eff / Q). Current from power: I = (V_oc - sqrt(V_oc^2 - 4 R P)) / 2R;
//   no real root is the `no_solution` event and ends the prediction.
// - Integration: the parametric form is exact per segment (SoC is linear in time at constant
//   power, and every event is a threshold on V_oc, monotone in SoC, found by bisection only when
//   it happens). The cell form integrates piecewise per OCV piece by default (see
//   CellIntegration), or with classical RK4 at steps of at most `max_step_s` (the reference).
// - Pessimistic corner (prognostics.md): hover power x1.2, forward factor 1, capacity x0.9,
//   resistance x1.5, the worst wind as a pure headwind on every segment, start SoC - 2 sigma.
//   The model is monotone in each, so at every segment end the corner's SoC and voltage are no
//   higher, and its current no lower, than those of any run with parameters inside that box.
// - Hot path: `predict` allocates nothing unless a trace vector is passed; no I/O, no clock.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"

namespace haven::prognostics {

inline constexpr double kGravityMps2 = 9.81;
inline constexpr double kSeaLevelAirDensityKgpm3 = 1.225;

// ---------------------------------------------------------------------------------------------
// Power demand
struct RotorcraftParams {
  double mass_kg = 0.0;
  int rotor_count = 0;
  double rotor_radius_m = 0.0;
  double hover_efficiency = 0.0;  // overall eta: figure of merit x motor x ESC, (0, 1]
  double climb_efficiency = 0.0;  // eta_climb, (0, 1]; 0.4 - 0.7 is conservative
  double drag_area_m2 = 0.0;      // C_D * A_f, the parasite drag area
  double avionics_power_w = 0.0;  // P_av: avionics and payload
  double air_density_kgpm3 = kSeaLevelAirDensityKgpm3;
};

// Multipliers of the power model; the identity is the nominal model.
struct PowerFactors {
  double hover_factor = 1.0;        // multiplies the hover power P_h (rotor and avionics)
  bool forward_factor_one = false;  // true: no translational-lift benefit (v_i / v_h = 1)
};

class PowerModel {
 public:
  PowerModel() = default;
  explicit PowerModel(const RotorcraftParams& params);

  const RotorcraftParams& params() const { return params_; }
  double disk_area_m2() const { return disk_area_m2_; }
  double thrust_n() const { return thrust_n_; }
  double hover_induced_velocity_mps() const { return v_h_mps_; }
  double ideal_hover_power_w() const { return thrust_n_ * v_h_mps_; }
  // Electrical hover power P_h, avionics included.
  double hover_power_w() const { return hover_power_w_; }
  // v_i / v_h at this airspeed (1 at rest, decreasing).
  double forward_factor(double airspeed_mps) const;
  // Electrical power at this airspeed and vertical speed (+ up), m/s.
  double power_w(double airspeed_mps, double climb_mps, PowerFactors factors = {}) const;

 private:
  RotorcraftParams params_{};
  double disk_area_m2_ = 0.0;
  double thrust_n_ = 0.0;
  double v_h_mps_ = 0.0;
  double hover_power_w_ = 0.0;
  double rotor_hover_power_w_ = 0.0;  // P_h - P_av
  double drag_coefficient_ = 0.0;     // 1/2 rho CdA / eta, W per (m/s)^3
};

// ---------------------------------------------------------------------------------------------
// Battery
// Sierra, Orchard, Goebel, Kulkarni (2019): V_oc = v_L - lambda^(gamma SoC) - mu exp(-beta
// sqrt(SoC)).
struct ParametricBattery {
  double energy_j = 0.0;  // E_crit
  double v_l_v = 0.0;
  double lambda = 0.0;
  double gamma = 0.0;
  double mu_v = 0.0;
  double beta = 0.0;
  double resistance_ohm = 0.0;
};
// The published 3S pack of that study.
ParametricBattery sierra_2019_3s();

struct OcvPoint {
  double soc_fraction = 0.0;
  double voltage_v = 0.0;
};

// A pack of identical cells: `series` cells in series, `parallel` strings in parallel.
struct CellPack {
  int series = 0;
  int parallel = 0;
  std::vector<OcvPoint>
      cell_ocv;  // >= 11 points, SoC strictly increasing 0 ... 1, V non-decreasing
  double cell_resistance_ohm = 0.0;
  double cell_capacity_ah = 0.0;
  double peukert_exponent = 1.0;     // 1 = no Peukert effect
  double peukert_rated_hours = 1.0;  // the discharge time at which cell_capacity_ah is rated
};

enum class BatteryForm { parametric, cell_pack };

struct BatteryParams {
  BatteryForm form = BatteryForm::parametric;
  ParametricBattery parametric{};
  CellPack pack{};
};

// Multipliers of the battery; the identity is the nominal pack.
struct BatteryFactors {
  double capacity_factor = 1.0;
  double resistance_factor = 1.0;
};

// A battery ready to evaluate: immutable, cheap to copy apart from the OCV table.
class Battery {
 public:
  Battery() = default;
  explicit Battery(const BatteryParams& params);

  BatteryForm form() const { return form_; }
  int series_cells() const { return series_; }
  // Open-circuit voltage of the pack, SoC clamped to [0, 1].
  double ocv_v(double soc_fraction) const;
  double resistance_ohm(BatteryFactors f = {}) const {
    return resistance_ohm_ * f.resistance_factor;
  }
  // Energy of the full pack, J (E_crit; for a cell pack the area under its OCV curve).
  double energy_j(BatteryFactors f = {}) const { return energy_j_ * f.capacity_factor; }
  // Charge of the full pack, C (for the parametric form energy_j / mean OCV, informative only).
  double charge_c(BatteryFactors f = {}) const { return charge_c_ * f.capacity_factor; }
  // Current that delivers `power_w` at this SoC; nullopt when there is no real solution.
  std::optional<double> current_a(double soc_fraction, double power_w, BatteryFactors f = {}) const;
  // Loaded voltage V_oc - I R for this current.
  double loaded_voltage_v(double soc_fraction, double current_a, BatteryFactors f = {}) const;
  // dSoC/dt (<= 0) while delivering `power_w` with `current_a`.
  double soc_rate_per_s(double power_w, double current_a, BatteryFactors f = {}) const;

  // Cell pack: the Peukert exponent (1 for the parametric form).
  double peukert_exponent() const { return peukert_exponent_; }
  // Cell pack: the largest breakpoint of the OCV curve strictly below `soc_fraction` (0 counts
  // as one; V_oc is linear between consecutive breakpoints). 0 for the parametric form (its
  // curve is smooth) and for soc_fraction <= 0.
  double ocv_floor_soc(double soc_fraction) const;
  // Cell pack: the smallest SoC in [0, 1] whose open-circuit voltage is >= `voltage_v`
  // (the inverse of the monotone OCV table); +infinity when even a full pack is below it.
  // Parametric form: found by bisection to 1e-15.
  double soc_at_ocv(double voltage_v) const;

 private:
  friend class Predictor;
  // V_oc = v0 + slope (SoC - soc0) on [soc0, the next piece's soc0), pack volts.
  struct OcvPiece {
    double soc0 = 0.0;
    double v0 = 0.0;
    double slope = 0.0;
  };
  std::size_t piece_index(double soc) const;  // soc in [front, back) of the table
  std::vector<OcvPiece> pieces_;
  // A uniform grid over the table's SoC range: cell j holds the piece at its left edge, so a
  // lookup is one multiply and at most a step or two (exact, no binary search).
  std::vector<std::uint32_t> grid_;
  double grid_scale_ = 0.0;
  BatteryForm form_ = BatteryForm::parametric;
  ParametricBattery p_{};
  double log_lambda_gamma_ = 0.0;
  std::vector<OcvPoint> ocv_;  // pack voltages (cell x series)
  int series_ = 0;
  double resistance_ohm_ = 0.0;
  double energy_j_ = 0.0;
  double charge_c_ = 0.0;
  double peukert_exponent_ = 1.0;
  double peukert_reference_a_ = 1.0;  // pack current at the rated discharge time
  // The binomial series of x^(k-1) about x = 1, c_n = C(k-1, n), for the speed ratios of the
  // cell integration: computed once here, since every prediction reads it (a chain of nine
  // divisions per run otherwise). k = 1 gives x^0 = 1.
  std::array<double, 10> peukert_series_{1.0};
};

// ---------------------------------------------------------------------------------------------
// What is flown: a sequence of segments of constant conditions.
struct Segment {
  double duration_s = 0.0;
  double ground_speed_mps = 0.0;  // horizontal speed over ground
  double climb_mps = 0.0;         // vertical speed, + up
  double headwind_mps = 0.0;      // wind component against the track (negative: tailwind)
  double crosswind_mps = 0.0;     // wind component across the track
  // When finite, the electrical power of the segment, bypassing the power model (the corner
  // still multiplies it by its hover factor).
  double power_w = std::numeric_limits<double>::quiet_NaN();
};

// Airspeed of a segment: |ground velocity + wind| = hypot(V_g + headwind, crosswind).
double airspeed_mps(const Segment& segment);

enum class EventKind : std::uint8_t {
  reserve,         // SoC below the reserve
  voltage_cutoff,  // loaded voltage below the minimum
  current_limit,   // current above the pack's limit
  no_solution,     // the pack cannot deliver the power (no real current); prediction stops
  depleted,        // SoC reached 0 (clamped there)
};
inline constexpr std::size_t kEventKindCount = 5;
std::string_view to_string(EventKind kind);

struct Event {
  EventKind kind = EventKind::reserve;
  double t_s = 0.0;
  std::size_t segment = 0;  // index of the segment in which it happened
  double soc_fraction = 0.0;
  double voltage_v = 0.0;
  double current_a = 0.0;
};

// Thresholds of one run (nominal and pessimistic runs use different ones).
struct Limits {
  double reserve_soc_fraction = 0.0;  // in-flight reserve
  double min_voltage_v = 0.0;         // loaded pack voltage
  double max_current_a = std::numeric_limits<double>::infinity();
  double touchdown_reserve_soc_fraction = 0.0;
  double hover_allowance_s = 0.0;  // kept for a missed approach at the destination
};

// A point of the uncertainty box; the identity is the nominal run.
struct Perturbation {
  PowerFactors power{};
  BatteryFactors battery{};
  double wind_mps = 0.0;          // > 0: every segment flies into max(this, |wind|) of headwind
  double start_soc_offset = 0.0;  // added to the start SoC (<= 0 in the corner)
};

// The box's far corner (prognostics.md).
struct Uncertainty {
  double hover_factor = 1.2;
  bool forward_factor_one = true;
  double capacity_factor = 0.9;
  double resistance_factor = 1.5;
  double worst_wind_mps = 0.0;
  double start_soc_sigma = 0.0;  // 1 sigma of the start SoC estimate; the corner uses -2 sigma
  Perturbation corner() const;
};

struct Sample {
  double t_s = 0.0;
  double soc_fraction = 0.0;
  double voltage_v = 0.0;
  double current_a = 0.0;
  double power_w = 0.0;
};

struct Prediction {
  bool completed = false;  // false when the prediction stopped at no_solution
  double end_t_s = 0.0;
  double start_soc_fraction = 0.0;
  double end_soc_fraction = 0.0;
  double end_voltage_v = 0.0;
  double min_voltage_v = std::numeric_limits<double>::infinity();
  double max_current_a = 0.0;
  double energy_j = 0.0;  // electrical energy drawn
  // First occurrence of each kind (indexed by EventKind), and the first of all.
  std::array<std::optional<Event>, kEventKindCount> events{};
  std::optional<Event> first_event;
  // (SoC_end - reserve) * E / P_h: hover time left at the end above the in-flight reserve.
  double remaining_hover_s = 0.0;
  // SoC_end - touchdown reserve - the hover allowance's share of the pack: >= 0 is safe.
  double touchdown_margin_soc = 0.0;
  const std::optional<Event>& event(EventKind kind) const {
    return events[static_cast<std::size_t>(kind)];
  }
};

// How the cell form integrates (the parametric form is always exact per segment).
enum class CellIntegration {
  // Default. Power is constant over a segment and V_oc linear on each OCV piece, and there the
  // time is a closed form of the current (u = P / I + R I, so dt/dI = Q I_ref^(k-1) / m
  // (P I^(-2-k) - R I^(-k)) integrates exactly for any Peukert exponent k): the time to the
  // breakpoint below, to the collapse and to every event (each a threshold on V_oc, its SoC in
  // closed form) is exact. A segment's end inside a piece is one 4th-order Taylor step of the
  // SoC drop from the step's start (accepted when its error bound is < 1e-13 of SoC; typical
  // legs), else one RK4 step (at most 0.05 of SoC and 5 % of change in the rate), else the
  // closed form solved by Newton (long spans, near the collapse). Agrees with `rk4` at 0.01 s
  // within 1e-7 of SoC and 0.01 s of event time, and with an independent RK4 oracle at 0.01 s
  // within 1e-7 and 0.02 s (energy_test.cpp properties). Cost: about one power-model call
  // and a few dozen flops per segment (one pow), the closed form (log1p, expm1) per breakpoint.
  piecewise,
  // The reference: classical RK4 with steps of at most `max_step_s`, events by bisection.
  rk4,
};

struct PredictOptions {
  double max_step_s = 10.0;  // RK4 step of the cell form with CellIntegration::rk4
  double sample_dt_s = 1.0;  // trace spacing when a trace is requested
  CellIntegration cell_integration = CellIntegration::piecewise;
};

class Predictor {
 public:
  Predictor() = default;
  Predictor(PowerModel power, BatteryParams battery);

  const PowerModel& power_model() const { return power_; }
  const BatteryParams& battery_params() const { return battery_params_; }
  const Battery& battery() const { return battery_; }

  // Electrical power of one segment under a perturbation.
  double segment_power_w(const Segment& segment, const Perturbation& perturbation = {}) const;

  // One run from `start_soc_fraction` at t = 0. `trace` (optional) receives samples every
  // `options.sample_dt_s`, at every segment boundary and at the end.
  Prediction predict(std::span<const Segment> segments, double start_soc_fraction,
                     const Limits& limits, const Perturbation& perturbation = {},
                     const PredictOptions& options = {},
                     std::vector<Sample>* trace = nullptr) const;

  // Pack energy under these factors, J.
  double energy_j(const BatteryFactors& factors = {}) const { return battery_.energy_j(factors); }

 private:
  PowerModel power_{};
  BatteryParams battery_params_{};
  Battery battery_{};
};

// Nominal and pessimistic runs of one plan.
struct PredictionPair {
  Prediction nominal;
  Prediction pessimistic;
};

PredictionPair predict_pair(const Predictor& predictor, std::span<const Segment> segments,
                            double start_soc_fraction, const Limits& nominal_limits,
                            const Limits& pessimistic_limits, const Uncertainty& uncertainty,
                            const PredictOptions& options = {});

}  // namespace haven::prognostics
