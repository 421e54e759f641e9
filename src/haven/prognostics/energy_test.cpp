#include "haven/prognostics/energy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/prognostics/aircraft.hpp"

namespace haven::prognostics {
namespace {

// The S1000+ of examples/s1000/aircraft.yaml, written out here so the test does not depend on
// the file.
RotorcraftParams s1000() {
  return RotorcraftParams{.mass_kg = 9.5,
                          .rotor_count = 8,
                          .rotor_radius_m = 0.1905,
                          .hover_efficiency = 0.42,
                          .climb_efficiency = 0.5,
                          .drag_area_m2 = 0.08,
                          .avionics_power_w = 70.0,
                          .air_density_kgpm3 = 1.225};
}

CellPack lipo_6s2p() {
  CellPack pack;
  pack.series = 6;
  pack.parallel = 2;
  pack.cell_capacity_ah = 10.0;
  pack.cell_resistance_ohm = 0.003;
  const double v[] = {3.27, 3.61, 3.69, 3.73, 3.77, 3.81, 3.86, 3.92, 3.98, 4.07, 4.20};
  for (int i = 0; i <= 10; ++i) pack.cell_ocv.push_back({i / 10.0, v[i]});
  return pack;
}

BatteryParams parametric(ParametricBattery p = sierra_2019_3s()) {
  return BatteryParams{.form = BatteryForm::parametric, .parametric = p, .pack = {}};
}
BatteryParams cells(CellPack pack = lipo_6s2p()) {
  return BatteryParams{.form = BatteryForm::cell_pack, .parametric = {}, .pack = std::move(pack)};
}

Segment fixed_power(double duration_s, double power_w) {
  Segment s;
  s.duration_s = duration_s;
  s.power_w = power_w;
  return s;
}

// --- power model -----------------------------------------------------------------------------
TEST(PowerModel, HoverPowerIsMomentumTheoryOverEfficiencyPlusAvionics) {
  const PowerModel model(s1000());
  // By hand: T = 9.5 * 9.81 = 93.195 N; A = 8 pi 0.1905^2 = 0.912073 m^2;
  // P_ideal = T^1.5 / sqrt(2 * 1.225 * A) = 899.68 / 1.494851 = 601.85 W.
  EXPECT_NEAR(model.thrust_n(), 93.195, 1e-9);
  EXPECT_NEAR(model.disk_area_m2(), 0.912073, 1e-6);
  EXPECT_NEAR(model.ideal_hover_power_w(), 601.85, 0.05);
  EXPECT_NEAR(model.hover_induced_velocity_mps(), 6.458, 0.001);
  EXPECT_NEAR(model.hover_power_w(), 601.85 / 0.42 + 70.0, 0.2);  // ~1503 W (prognostics.md)
  EXPECT_DOUBLE_EQ(model.power_w(0.0, 0.0), model.hover_power_w());
}

TEST(PowerModel, HoverPowerScalesWithMassToTheOneAndAHalfAndInverseRootDensity) {
  RotorcraftParams heavy = s1000();
  heavy.mass_kg *= 1.3;
  heavy.air_density_kgpm3 = 1.0;
  heavy.avionics_power_w = 0.0;
  RotorcraftParams ref = s1000();
  ref.avionics_power_w = 0.0;
  const double expected =
      PowerModel(ref).hover_power_w() * std::pow(1.3, 1.5) * std::sqrt(1.225 / 1.0);
  EXPECT_NEAR(PowerModel(heavy).hover_power_w(), expected, 1e-9 * expected);
}

TEST(PowerModel, ForwardFactorSolvesTheInducedVelocityQuartic) {
  const PowerModel model(s1000());
  const double vh = model.hover_induced_velocity_mps();
  for (double v : {0.0, 1.0, 2.0, 5.0, 10.0, 30.0}) {
    const double vi = model.forward_factor(v) * vh;
    EXPECT_NEAR(vi * vi * vi * vi + v * v * vi * vi - vh * vh * vh * vh, 0.0,
                1e-9 * vh * vh * vh * vh)
        << "V = " << v;
  }
}

TEST(PowerModel, ForwardPowerMatchesTheTableOfPrognosticsMd) {
  // "At 2-5 m/s forward power is 0.98-0.88 of hover" for the S1000+ class.
  const PowerModel model(s1000());
  EXPECT_NEAR(model.power_w(2.0, 0.0) / model.hover_power_w(), 0.98, 0.01);
  EXPECT_NEAR(model.power_w(5.0, 0.0) / model.hover_power_w(), 0.88, 0.01);
  // And it falls monotonically between them.
  EXPECT_LT(model.power_w(5.0, 0.0), model.power_w(3.0, 0.0));
  EXPECT_LT(model.power_w(3.0, 0.0), model.power_w(2.0, 0.0));
}

TEST(PowerModel, ClimbAddsWeightTimesRateOverClimbEfficiency) {
  const PowerModel model(s1000());
  const double added = model.power_w(0.0, 2.0) - model.power_w(0.0, 0.0);
  EXPECT_NEAR(added, 93.195 * 2.0 / 0.5, 1e-9);
  EXPECT_NEAR(model.power_w(4.0, 1.0) - model.power_w(4.0, 0.0), 93.195 / 0.5, 1e-9);
}

TEST(PowerModel, DescentNeverCostsLessThanHover) {
  const PowerModel model(s1000());
  for (double v : {0.0, 2.0, 5.0, 8.0})
    for (double vz : {-0.5, -1.5, -3.0}) {
      EXPECT_GE(model.power_w(v, vz), model.hover_power_w()) << v << " " << vz;
      EXPECT_GE(model.power_w(v, vz), model.power_w(v, 0.0));
    }
  EXPECT_DOUBLE_EQ(model.power_w(0.0, -1.0), model.hover_power_w());
}

TEST(PowerModel, WindChangesTheAirspeedNotTheTimeline) {
  const Predictor predictor(PowerModel(s1000()), parametric());
  Segment calm;
  calm.duration_s = 100;
  calm.ground_speed_mps = 5;
  Segment head = calm;
  head.headwind_mps = 3;
  Segment cross = calm;
  cross.crosswind_mps = 4;
  EXPECT_DOUBLE_EQ(airspeed_mps(head), 8.0);
  EXPECT_DOUBLE_EQ(airspeed_mps(cross), std::hypot(5.0, 4.0));
  EXPECT_DOUBLE_EQ(predictor.segment_power_w(head), predictor.power_model().power_w(8.0, 0.0));
}

// --- battery ---------------------------------------------------------------------------------
TEST(Battery, ParametricOpenCircuitVoltageAndCurrentByHand) {
  const Battery battery(parametric());
  // V_oc(1) = 11.148 - 0.046^3.355 - 2.759 exp(-8.482) = 11.148 - 3.26e-5 - 5.713e-4.
  EXPECT_NEAR(battery.ocv_v(1.0), 11.147396, 1e-5);
  // V_oc(0) = 11.148 - 1 - 2.759 = 7.389.
  EXPECT_NEAR(battery.ocv_v(0.0), 7.389, 1e-12);
  EXPECT_NEAR(battery.ocv_v(-0.5), 7.389, 1e-12);  // clamped
  // 100 W at SoC 1: I = (V - sqrt(V^2 - 4 R P)) / 2R with R = 0.027.
  const double v = 11.147396;
  const double i = (v - std::sqrt(v * v - 4 * 0.027 * 100)) / (2 * 0.027);
  ASSERT_TRUE(battery.current_a(1.0, 100.0));
  EXPECT_NEAR(*battery.current_a(1.0, 100.0), i, 1e-5);
  EXPECT_NEAR(i, 9.1746, 0.0005);
  EXPECT_NEAR(battery.loaded_voltage_v(1.0, i), v - i * 0.027, 1e-5);
  // The pack delivers at most V^2 / 4R = 1150 W here; more has no real current.
  EXPECT_FALSE(battery.current_a(1.0, 1200.0));
}

TEST(Battery, CellPackScalesCellsInSeriesAndParallel) {
  const Battery battery(cells());
  EXPECT_NEAR(battery.ocv_v(1.0), 6 * 4.20, 1e-12);
  EXPECT_NEAR(battery.ocv_v(0.55), 6 * (3.81 + 3.86) / 2, 1e-12);
  EXPECT_NEAR(battery.resistance_ohm(), 0.003 * 6 / 2, 1e-15);
  EXPECT_NEAR(battery.charge_c(), 20.0 * 3600.0, 1e-9);
  // At 1500 W and SoC 1: I = (25.2 - sqrt(25.2^2 - 4 * 0.009 * 1500)) / 0.018.
  const double i = (25.2 - std::sqrt(25.2 * 25.2 - 4 * 0.009 * 1500)) / 0.018;
  EXPECT_NEAR(*battery.current_a(1.0, 1500.0), i, 1e-9);
  EXPECT_NEAR(battery.soc_rate_per_s(1500.0, i), -i / 72000.0, 1e-15);
}

TEST(Battery, ConstantPowerEmptiesTheParametricPackInEOverP) {
  ParametricBattery p = sierra_2019_3s();
  p.resistance_ohm = 0.0;  // no voltage effect
  const Predictor predictor(PowerModel(s1000()), parametric(p));
  const Segment s = fixed_power(5000.0, 100.0);
  const Prediction r = predictor.predict({&s, 1}, 1.0, Limits{});
  ASSERT_TRUE(r.event(EventKind::depleted));
  EXPECT_NEAR(r.event(EventKind::depleted)->t_s, 202426.858 / 100.0, 1e-6);
  EXPECT_NEAR(r.energy_j, 100.0 * 5000.0, 1e-6);
  EXPECT_EQ(r.end_soc_fraction, 0.0);  // clamped, not negative
}

TEST(Battery, SocNeverGoesBelowZero) {
  for (const BatteryParams& params : {parametric(), cells()}) {
    const Predictor predictor(PowerModel(s1000()), params);
    const Segment s = fixed_power(100000.0, 50.0);
    std::vector<Sample> trace;
    PredictOptions options;
    options.sample_dt_s = 500.0;
    const Prediction r = predictor.predict({&s, 1}, 0.5, Limits{}, {}, options, &trace);
    EXPECT_EQ(r.end_soc_fraction, 0.0);
    ASSERT_TRUE(r.event(EventKind::depleted));
    for (const Sample& x : trace) EXPECT_GE(x.soc_fraction, 0.0);
  }
}

TEST(Prediction, ANotANumberStartChargeIsAnEmptyPack) {
  for (const BatteryParams& params : {parametric(), cells()}) {
    const Predictor predictor(PowerModel(s1000()), params);
    const Segment s = fixed_power(10.0, 50.0);
    const Prediction r = predictor.predict({&s, 1}, std::nan(""), Limits{});
    EXPECT_EQ(r.start_soc_fraction, 0.0);
    EXPECT_EQ(r.end_soc_fraction, 0.0);
    ASSERT_TRUE(r.event(EventKind::depleted));
    EXPECT_EQ(r.event(EventKind::depleted)->t_s, 0.0);
  }
}

// Independent reference: explicit Euler at 1 ms on the formulas of prognostics.md.
struct Reference {
  double reserve_t = -1, cutoff_t = -1, current_t = -1, end_soc = 0;
};
Reference euler_parametric(double power_w, double duration_s, double soc, double reserve,
                           double min_v, double max_i) {
  const ParametricBattery p = sierra_2019_3s();
  Reference ref;
  const double dt = 1e-3;
  for (double t = 0; t < duration_s; t += dt) {
    const double s = std::max(soc, 0.0);
    const double voc =
        p.v_l_v - std::pow(p.lambda, p.gamma * s) - p.mu_v * std::exp(-p.beta * std::sqrt(s));
    const double i =
        (voc - std::sqrt(voc * voc - 4 * p.resistance_ohm * power_w)) / (2 * p.resistance_ohm);
    const double v = voc - i * p.resistance_ohm;
    if (ref.reserve_t < 0 && s < reserve) ref.reserve_t = t;
    if (ref.cutoff_t < 0 && v < min_v) ref.cutoff_t = t;
    if (ref.current_t < 0 && i > max_i) ref.current_t = t;
    soc -= power_w * dt / p.energy_j;
  }
  ref.end_soc = std::max(soc, 0.0);
  return ref;
}

TEST(Prediction, ParametricEventsHappenAtTheReferenceTimes) {
  const Predictor predictor(PowerModel(s1000()), parametric());
  const Segment s = fixed_power(1650.0, 120.0);
  Limits limits;
  limits.reserve_soc_fraction = 0.3;
  limits.min_voltage_v = 9.6;
  limits.max_current_a = 12.0;
  const Prediction r = predictor.predict({&s, 1}, 1.0, limits);
  const Reference ref = euler_parametric(120.0, 1650.0, 1.0, 0.3, 9.6, 12.0);
  ASSERT_TRUE(r.event(EventKind::reserve));
  ASSERT_TRUE(r.event(EventKind::voltage_cutoff));
  ASSERT_TRUE(r.event(EventKind::current_limit));
  ASSERT_GT(ref.cutoff_t, 0);
  ASSERT_GT(ref.current_t, 0);
  // Reserve: SoC is linear, t = 0.7 E / P exactly.
  EXPECT_NEAR(r.event(EventKind::reserve)->t_s, 0.7 * 202426.858 / 120.0, 1e-6);
  EXPECT_NEAR(r.event(EventKind::reserve)->t_s, ref.reserve_t, 0.01);
  EXPECT_NEAR(r.event(EventKind::voltage_cutoff)->t_s, ref.cutoff_t, 0.01);
  EXPECT_NEAR(r.event(EventKind::current_limit)->t_s, ref.current_t, 0.01);
  EXPECT_NEAR(r.end_soc_fraction, ref.end_soc, 1e-5);
  ASSERT_TRUE(r.first_event);
  EXPECT_EQ(r.first_event->t_s,
            std::min({r.event(EventKind::reserve)->t_s, r.event(EventKind::voltage_cutoff)->t_s,
                      r.event(EventKind::current_limit)->t_s}));
  EXPECT_TRUE(r.completed);
}

TEST(Prediction, PowerBeyondThePackIsANoSolutionEventThatStopsThePrediction) {
  const Predictor predictor(PowerModel(s1000()), parametric());
  const Segment segments[] = {fixed_power(60.0, 100.0), fixed_power(60.0, 2000.0),
                              fixed_power(60.0, 100.0)};
  const Prediction r = predictor.predict(segments, 1.0, Limits{});
  ASSERT_TRUE(r.event(EventKind::no_solution));
  EXPECT_EQ(r.event(EventKind::no_solution)->t_s, 60.0);
  EXPECT_EQ(r.event(EventKind::no_solution)->segment, 1u);
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.end_t_s, 60.0);
}

TEST(Prediction, NoSolutionInsideASegmentIsFoundWhereTheDiscriminantVanishes) {
  // 900 W from the Sierra pack: solvable while V_oc^2 >= 4 R P, i.e. V_oc >= 9.859 V.
  const Predictor predictor(PowerModel(s1000()), parametric());
  const Segment s = fixed_power(400.0, 900.0);
  const Prediction r = predictor.predict({&s, 1}, 1.0, Limits{});
  ASSERT_TRUE(r.event(EventKind::no_solution));
  const double t = r.event(EventKind::no_solution)->t_s;
  const Battery b(parametric());
  const double soc_at = 1.0 - 900.0 * t / 202426.858;
  EXPECT_NEAR(b.ocv_v(soc_at), 2.0 * std::sqrt(0.027 * 900.0), 1e-6);
}

// The cell form integrates with RK4; an independent 1 ms Euler on the same formulas agrees.
TEST(Prediction, CellPackMatchesAFineEulerReference) {
  CellPack pack = lipo_6s2p();
  pack.peukert_exponent = 1.05;
  const Predictor predictor(PowerModel(s1000()), cells(pack));
  const Segment segments[] = {fixed_power(30, 1900), fixed_power(600, 1500),
                              fixed_power(200, 1600)};
  Limits limits;
  limits.reserve_soc_fraction = 0.4;
  const Prediction r = predictor.predict(segments, 0.95, limits);
  // Reference.
  const double volts[] = {3.27, 3.61, 3.69, 3.73, 3.77, 3.81, 3.86, 3.92, 3.98, 4.07, 4.20};
  auto ocv = [&](double s) {
    s = std::clamp(s, 0.0, 1.0);
    const int k = std::min(9, static_cast<int>(s * 10));
    return 6 * (volts[k] + (s * 10 - k) * (volts[k + 1] - volts[k]));
  };
  double soc = 0.95, t = 0, reserve_t = -1;
  const double dt = 1e-3;
  for (const Segment& seg : segments)
    for (double u = 0; u < seg.duration_s - 1e-9; u += dt, t += dt) {
      const double v = ocv(soc);
      const double i = (v - std::sqrt(v * v - 4 * 0.009 * seg.power_w)) / (2 * 0.009);
      if (reserve_t < 0 && soc < 0.4) reserve_t = t;
      soc -= i * std::pow(i / 20.0, 0.05) / 72000.0 * dt;
    }
  EXPECT_NEAR(r.end_soc_fraction, soc, 2e-5);
  ASSERT_TRUE(r.event(EventKind::reserve));
  EXPECT_NEAR(r.event(EventKind::reserve)->t_s, reserve_t, 0.5);
}

TEST(Prediction, RemainingHoverTimeAndTouchdownMargin) {
  const Predictor predictor(PowerModel(s1000()), parametric());
  const Segment s = fixed_power(100.0, 100.0);
  Limits limits;
  limits.reserve_soc_fraction = 0.2;
  limits.touchdown_reserve_soc_fraction = 0.25;
  limits.hover_allowance_s = 60.0;
  const Prediction r = predictor.predict({&s, 1}, 0.9, limits);
  const double e = 202426.858;
  const double ph = predictor.power_model().hover_power_w();
  const double soc_end = 0.9 - 100.0 * 100.0 / e;
  EXPECT_NEAR(r.end_soc_fraction, soc_end, 1e-12);
  EXPECT_NEAR(r.remaining_hover_s, (soc_end - 0.2) * e / ph, 1e-9);
  EXPECT_NEAR(r.touchdown_margin_soc, soc_end - 0.25 - 60.0 * ph / e, 1e-12);
}

TEST(Prediction, TraceHasOneSamplePerSecondAndEndsAtTheEnd) {
  const Predictor predictor(PowerModel(s1000()), cells());
  const Segment segments[] = {fixed_power(10.5, 1500), fixed_power(5, 1600)};
  std::vector<Sample> trace;
  const Prediction r = predictor.predict(segments, 1.0, Limits{}, {}, {}, &trace);
  ASSERT_FALSE(trace.empty());
  EXPECT_EQ(trace.front().t_s, 0.0);
  EXPECT_DOUBLE_EQ(trace.back().t_s, 15.5);
  EXPECT_DOUBLE_EQ(r.end_t_s, 15.5);
  for (std::size_t i = 1; i < trace.size(); ++i) {
    EXPECT_GE(trace[i].t_s, trace[i - 1].t_s);
    EXPECT_LE(trace[i].t_s - trace[i - 1].t_s, 1.0 + 1e-9);
    EXPECT_LE(trace[i].soc_fraction, trace[i - 1].soc_fraction);
  }
}

TEST(Prediction, PessimisticCornerIsWorseThanNominal) {
  Uncertainty u;
  u.worst_wind_mps = 6.0;
  u.start_soc_sigma = 0.02;
  const Predictor predictor(PowerModel(s1000()), cells());
  Segment cruise;
  cruise.duration_s = 600;
  cruise.ground_speed_mps = 5;
  const PredictionPair pair = predict_pair(predictor, {&cruise, 1}, 0.95, Limits{}, Limits{}, u);
  EXPECT_LT(pair.pessimistic.end_soc_fraction, pair.nominal.end_soc_fraction - 0.04);
  EXPECT_LT(pair.pessimistic.min_voltage_v, pair.nominal.min_voltage_v);
  EXPECT_NEAR(pair.pessimistic.start_soc_fraction, 0.91, 1e-12);
}

// --- the corner bounds the box (prognostics.md "Uncertainty and reserves") ------------------
RC_GTEST_PROP(Prediction, PessimisticCornerBoundsEveryRunInsideItsBox, ()) {
  const bool use_cells = *rc::gen::arbitrary<bool>();
  // The Sierra pack is a small 3S: pair it with a small quadcopter (about 200 W in hover).
  RotorcraftParams small = s1000();
  small.mass_kg = 1.5;
  small.rotor_count = 4;
  small.rotor_radius_m = 0.127;
  small.avionics_power_w = 10.0;
  const Predictor predictor(PowerModel(use_cells ? s1000() : small),
                            use_cells ? cells() : parametric());
  const double scale = use_cells ? 1.0 : 0.08;  // the Sierra pack is a small 3S
  const int n = *rc::gen::inRange(1, 6);
  std::vector<Segment> segments;
  for (int i = 0; i < n; ++i) {
    Segment s;
    s.duration_s = *rc::gen::inRange(1, 300);
    if (*rc::gen::inRange(0, 4) == 0) {
      s.power_w = *rc::gen::inRange(0, 1800) * scale;
    } else {
      s.ground_speed_mps = *rc::gen::inRange(0, 100) / 10.0;
      s.climb_mps = *rc::gen::inRange(-20, 25) / 10.0;
      s.headwind_mps = *rc::gen::inRange(-50, 50) / 10.0;
      s.crosswind_mps = *rc::gen::inRange(-30, 30) / 10.0;
    }
    segments.push_back(s);
  }
  Uncertainty box;
  box.worst_wind_mps = 7.0;
  box.start_soc_sigma = 0.02;
  Perturbation p;
  p.power.hover_factor = 1.0 + *rc::gen::inRange(0, 200) / 1000.0;
  p.power.forward_factor_one = *rc::gen::arbitrary<bool>();
  p.battery.capacity_factor = 0.9 + *rc::gen::inRange(0, 100) / 1000.0;
  p.battery.resistance_factor = 1.0 + *rc::gen::inRange(0, 500) / 1000.0;
  p.wind_mps = *rc::gen::arbitrary<bool>() ? *rc::gen::inRange(0, 70) / 10.0 : 0.0;
  p.start_soc_offset = -*rc::gen::inRange(0, 40) / 1000.0;
  const double start = *rc::gen::inRange(300, 1000) / 1000.0;
  Limits limits;
  limits.reserve_soc_fraction = 0.25;
  limits.min_voltage_v = use_cells ? 6 * 3.5 : 9.0;
  limits.max_current_a = use_cells ? 90.0 : 30.0;

  const Prediction run = predictor.predict(segments, start, limits, p);
  const Prediction corner = predictor.predict(segments, start, limits, box.corner());
  RC_ASSERT(run.completed || !corner.completed);
  constexpr double kTol = 1e-6;
  RC_ASSERT(corner.end_soc_fraction <= run.end_soc_fraction + kTol || !corner.completed);
  // A corner that collapsed (no real current) is worse than anything; its extremes stop there.
  RC_ASSERT(corner.min_voltage_v <= run.min_voltage_v + kTol || !corner.completed);
  RC_ASSERT(corner.max_current_a >= run.max_current_a - kTol || !corner.completed);
  RC_ASSERT(corner.energy_j >= run.energy_j - kTol || !corner.completed);
  for (std::size_t k = 0; k < kEventKindCount; ++k) {
    if (!run.events[k]) continue;
    RC_ASSERT(corner.events[k] ||
              (!corner.completed && corner.end_t_s <= run.events[k]->t_s + 1e-3));
    if (corner.events[k]) RC_ASSERT(corner.events[k]->t_s <= run.events[k]->t_s + 1e-3);
  }
}

// --- the piecewise cell integration against the fine-step reference ---------------------------
// A random OCV table (>= 11 points, SoC 0 ... 1, voltages non-decreasing, flat pieces allowed).
CellPack random_pack() {
  CellPack pack;
  pack.series = *rc::gen::inRange(3, 13);
  pack.parallel = *rc::gen::inRange(1, 5);
  pack.cell_capacity_ah = *rc::gen::inRange(20, 200) / 10.0;
  pack.cell_resistance_ohm = *rc::gen::inRange(1, 200) / 10000.0;
  pack.peukert_exponent =
      *rc::gen::arbitrary<bool>() ? 1.0 : 1.0 + *rc::gen::inRange(0, 150) / 1000.0;
  const int n = *rc::gen::inRange(11, 25);
  std::vector<double> socs{0.0, 1.0};
  while (static_cast<int>(socs.size()) < n) socs.push_back(*rc::gen::inRange(1, 10000) / 10000.0);
  std::sort(socs.begin(), socs.end());
  socs.erase(std::unique(socs.begin(), socs.end()), socs.end());
  double v = *rc::gen::inRange(300, 340) / 100.0;
  for (double x : socs) {
    pack.cell_ocv.push_back({x, v});
    v += *rc::gen::inRange(0, 4) == 0 ? 0.0 : *rc::gen::inRange(1, 200) / 1000.0;
  }
  return pack;
}

// An independent OCV lookup: linear scan and interpolation on the cell table.
double plain_ocv(const CellPack& pack, double soc) {
  soc = std::clamp(soc, 0.0, 1.0);
  const auto& t = pack.cell_ocv;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (soc <= t[i + 1].soc_fraction) {
      const double w = (soc - t[i].soc_fraction) / (t[i + 1].soc_fraction - t[i].soc_fraction);
      return pack.series * (t[i].voltage_v + w * (t[i + 1].voltage_v - t[i].voltage_v));
    }
  return pack.series * t.back().voltage_v;
}

RC_GTEST_PROP(Battery, GridLookupAndInverseAgreeWithAPlainScanOfTheTable, ()) {
  const CellPack pack = random_pack();
  const Battery battery(cells(pack));
  for (int k = 0; k < 20; ++k) {
    // Random SoCs and, as often, the breakpoints themselves.
    const double soc =
        *rc::gen::arbitrary<bool>()
            ? *rc::gen::inRange(-100, 10101) / 10000.0
            : pack.cell_ocv[*rc::gen::inRange<std::size_t>(0, pack.cell_ocv.size())].soc_fraction;
    const double v = battery.ocv_v(soc);
    RC_ASSERT(std::abs(v - plain_ocv(pack, soc)) <= 1e-12 * v);
    // The floor is a breakpoint (or 0) strictly below, with no breakpoint between.
    const double floor = battery.ocv_floor_soc(soc);
    if (soc > 0.0) {
      RC_ASSERT(floor < std::min(soc, 1.0) || (soc > 1.0 && floor == 1.0));
      for (const OcvPoint& p : pack.cell_ocv)
        RC_ASSERT(!(p.soc_fraction > floor && p.soc_fraction < std::min(soc, 1.0)));
    }
    // The inverse: the smallest SoC reaching the voltage.
    const double target = pack.series * *rc::gen::inRange(290, 460) / 100.0;
    const double inverse = battery.soc_at_ocv(target);
    if (!std::isfinite(inverse)) {
      RC_ASSERT(battery.ocv_v(1.0) < target);
    } else {
      RC_ASSERT(inverse >= 0.0 && inverse <= 1.0);
      RC_ASSERT(plain_ocv(pack, inverse) >= target - 1e-9);
      if (inverse > 1e-9) RC_ASSERT(plain_ocv(pack, inverse - 1e-9) < target + 1e-9);
    }
  }
}

// The default (piecewise) integration of the cell form agrees with the reference RK4 at 0.01 s
// steps: end SoC within 1e-7, voltages and currents within 1e-6 relative, event times within
// 0.01 s, on random packs, plans, limits and perturbations (depletion and collapse included).
RC_GTEST_PROP(Prediction, PiecewiseCellIntegrationMatchesTheFineStepReference, ()) {
  const CellPack pack = random_pack();
  const Predictor predictor(PowerModel(s1000()), cells(pack));
  const Battery& battery = predictor.battery();
  const double full_w = battery.ocv_v(1.0) * battery.charge_c() / 3600.0;  // ~1 h at 1 C
  const int n = *rc::gen::inRange(1, 5);
  std::vector<Segment> segments;
  for (int i = 0; i < n; ++i) {
    Segment s;
    s.duration_s = *rc::gen::inRange(1, 2000) / 10.0;
    if (*rc::gen::arbitrary<bool>()) {
      s.power_w = full_w * *rc::gen::inRange(0, 600) / 100.0;  // up to 6 C: collapses happen
    } else {
      s.ground_speed_mps = *rc::gen::inRange(0, 100) / 10.0;
      s.climb_mps = *rc::gen::inRange(-20, 25) / 10.0;
      s.headwind_mps = *rc::gen::inRange(-50, 50) / 10.0;
    }
    segments.push_back(s);
  }
  Limits limits;
  limits.reserve_soc_fraction = *rc::gen::inRange(0, 50) / 100.0;
  limits.min_voltage_v = pack.series * *rc::gen::inRange(300, 380) / 100.0;
  limits.max_current_a = *rc::gen::arbitrary<bool>() ? std::numeric_limits<double>::infinity()
                                                     : pack.parallel * pack.cell_capacity_ah *
                                                           *rc::gen::inRange(5, 60) / 10.0;
  Perturbation p;
  if (*rc::gen::arbitrary<bool>()) p = Uncertainty{}.corner();
  const double start = *rc::gen::inRange(50, 1001) / 1000.0;

  PredictOptions fine;
  fine.cell_integration = CellIntegration::rk4;
  fine.max_step_s = 0.01;  // at 0.1 s its own error reached 3e-7 at high C-rates (kinks)
  const Prediction ref = predictor.predict(segments, start, limits, p, fine);
  const Prediction fast = predictor.predict(segments, start, limits, p);

  RC_ASSERT(fast.completed == ref.completed);
  RC_ASSERT(std::abs(fast.end_t_s - ref.end_t_s) <= 0.01);
  RC_ASSERT(std::abs(fast.end_soc_fraction - ref.end_soc_fraction) <= 1e-7);
  RC_ASSERT(std::abs(fast.end_voltage_v - ref.end_voltage_v) <= 1e-6 * ref.end_voltage_v + 1e-6);
  RC_ASSERT(std::abs(fast.min_voltage_v - ref.min_voltage_v) <= 1e-6 * ref.min_voltage_v + 1e-6);
  RC_ASSERT(std::abs(fast.max_current_a - ref.max_current_a) <= 1e-6 * ref.max_current_a + 1e-6);
  // The energy is power x time: within 0.01 s of the largest power of the plan.
  double max_power_w = 0.0;
  for (const Segment& s : segments)
    max_power_w = std::max(max_power_w, predictor.segment_power_w(s, p));
  RC_ASSERT(std::abs(fast.energy_j - ref.energy_j) <= 1e-6 * ref.energy_j + 0.01 * max_power_w);
  for (std::size_t k = 0; k < kEventKindCount; ++k) {
    const auto& a = fast.events[k];
    const auto& b = ref.events[k];
    if (a && b) {
      RC_ASSERT(std::abs(a->t_s - b->t_s) <= 0.01);
      RC_ASSERT(a->segment == b->segment || std::abs(a->t_s - b->t_s) <= 0.01);
      RC_ASSERT(std::abs(a->soc_fraction - b->soc_fraction) <= 1e-6);
    } else if (a || b) {
      // Only a threshold met at the very end of the plan may be in one run and not the other.
      const auto& only = a ? a : b;
      RC_ASSERT(std::abs(only->t_s - fast.end_t_s) <= 0.01);
    }
  }
}

// --- the piecewise cell integration against an independent brute-force oracle ----------------
// Written from prognostics.md's formulas alone, sharing no code with energy.cpp but the power of
// a segment: OCV by a plain scan of the table, current from the quadratic, Peukert's charge
// rate, classical RK4 at 0.01 s (a step whose stage has no real current is split down to 1e-7 s,
// where the pack collapses), every event where its quantity crosses its threshold, by linear
// interpolation inside the step.
struct OracleRun {
  bool completed = true;
  double end_t_s = 0.0, end_soc = 0.0, min_voltage_v = std::numeric_limits<double>::infinity();
  double max_current_a = 0.0;
  std::array<double, kEventKindCount> event_t_s{-1, -1, -1, -1, -1};
};

OracleRun fine_step_oracle(const CellPack& pack, std::span<const double> powers_w,
                           std::span<const double> durations_s, double start_soc,
                           const Limits& limits, const Perturbation& p) {
  const double r =
      pack.cell_resistance_ohm * pack.series / pack.parallel * p.battery.resistance_factor;
  const double q = pack.cell_capacity_ah * pack.parallel * 3600.0 * p.battery.capacity_factor;
  const double i_ref = pack.cell_capacity_ah * pack.parallel / pack.peukert_rated_hours;
  // Current for `power` at `soc`; NaN when the quadratic has no real root.
  auto current = [&](double soc, double power) {
    const double v = plain_ocv(pack, soc);
    const double disc = v * v - 4.0 * r * power;
    if (power == 0.0) return 0.0;
    if (disc < 0.0 || v <= 0.0) return std::nan("");
    return (v - std::sqrt(disc)) / (2.0 * r);
  };
  auto rate = [&](double i) { return -i * std::pow(i / i_ref, pack.peukert_exponent - 1.0) / q; };
  OracleRun out;
  double soc = std::clamp(start_soc + p.start_soc_offset, 0.0, 1.0), t = 0.0;
  auto mark = [&](EventKind kind, double when) {
    double& slot = out.event_t_s[static_cast<std::size_t>(kind)];
    if (slot < 0.0) slot = when;
  };
  // Event quantities at a state, each oriented so that the event holds when it is below 0.
  auto margins = [&](double s, double i) {
    const double v = plain_ocv(pack, s) - i * r;
    return std::array<double, 3>{s - limits.reserve_soc_fraction, v - limits.min_voltage_v,
                                 limits.max_current_a - i};
  };
  auto note = [&](double s, double cur) {
    out.min_voltage_v = std::min(out.min_voltage_v, plain_ocv(pack, s) - cur * r);
    out.max_current_a = std::max(out.max_current_a, cur);
  };
  // Where the pack collapses it gives its largest power, at V_oc / 2.
  auto note_collapse = [&](double s, double power) {
    const double v = 0.5 * plain_ocv(pack, s);
    out.min_voltage_v = std::min(out.min_voltage_v, v);
    out.max_current_a = std::max(out.max_current_a, v > 0.0 ? power / v : 0.0);
  };
  for (std::size_t seg = 0; seg < powers_w.size(); ++seg) {
    const double power = powers_w[seg];
    double i = current(soc, power);
    if (std::isnan(i)) {
      note_collapse(soc, power);
      for (EventKind k :
           {EventKind::voltage_cutoff, EventKind::current_limit, EventKind::no_solution})
        mark(k, t);
      out.completed = false;
      break;
    }
    note(soc, i);
    std::array<double, 3> m0 = margins(soc, i);
    for (std::size_t k = 0; k < 3; ++k)
      if (m0[k] < 0.0) mark(static_cast<EventKind>(k), t);
    if (soc <= 0.0) mark(EventKind::depleted, t);
    const double end = t + durations_s[seg];
    while (t < end - 1e-12 && out.completed) {
      double dt = std::min(0.01, end - t);
      double next = soc;
      bool collapsed = false;
      for (;;) {
        const double i1 = current(soc, power);
        const double k1 = rate(i1);
        const double i2 = current(std::max(soc + 0.5 * dt * k1, 0.0), power);
        const double k2 = rate(i2);
        const double i3 = current(std::max(soc + 0.5 * dt * k2, 0.0), power);
        const double k3 = rate(i3);
        const double i4 = current(std::max(soc + dt * k3, 0.0), power);
        const double k4 = rate(i4);
        if (!std::isnan(i2 + i3 + i4)) {
          next = soc <= 0.0 ? 0.0 : soc + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;
          break;
        }
        if (dt < 1e-7) {
          collapsed = true;
          break;
        }
        dt *= 0.5;
      }
      if (collapsed) {
        note_collapse(soc, power);
        for (EventKind k :
             {EventKind::voltage_cutoff, EventKind::current_limit, EventKind::no_solution})
          mark(k, t);
        out.completed = false;
        break;
      }
      const double raw = next;
      next = std::max(next, 0.0);
      const double i_next = current(next, power);
      const std::array<double, 3> m1 = margins(next, i_next);
      for (std::size_t k = 0; k < 3; ++k)
        if (m0[k] >= 0.0 && m1[k] < 0.0)
          mark(static_cast<EventKind>(k), t + dt * m0[k] / (m0[k] - m1[k]));
      if (soc > 0.0 && raw <= 0.0) mark(EventKind::depleted, t + dt * soc / (soc - raw));
      soc = next;
      t += dt;
      m0 = m1;
      note(soc, i_next);
    }
    if (!out.completed) break;
  }
  out.end_t_s = t;
  out.end_soc = soc;
  return out;
}

// The default (piecewise) integration of the cell form against that oracle, on random packs
// (11-24 OCV points, flat pieces, Peukert 1-1.15), random plans (fixed powers up to 6 C, so
// that packs collapse, and flown segments), limits and the pessimistic corner: end SoC within
// 1e-7, event and end times within 0.02 s (the oracle's 0.01 s step), extremes within 1e-6.
RC_GTEST_PROP(Prediction, PiecewiseCellIntegrationMatchesAnIndependentFineStepOracle, ()) {
  CellPack pack = random_pack();
  pack.peukert_rated_hours = *rc::gen::inRange(5, 200) / 10.0;
  const Predictor predictor(PowerModel(s1000()), cells(pack));
  const Battery& battery = predictor.battery();
  const double full_w = battery.ocv_v(1.0) * battery.charge_c() / 3600.0;  // ~1 h at 1 C
  Perturbation p;
  if (*rc::gen::arbitrary<bool>()) p = Uncertainty{}.corner();
  const int n = *rc::gen::inRange(1, 5);
  std::vector<Segment> segments;
  std::vector<double> powers, durations;
  for (int i = 0; i < n; ++i) {
    Segment s;
    s.duration_s = *rc::gen::inRange(1, 2000) / 10.0;
    if (*rc::gen::arbitrary<bool>()) {
      s.power_w = full_w * *rc::gen::inRange(0, 600) / 100.0;
    } else {
      s.ground_speed_mps = *rc::gen::inRange(0, 100) / 10.0;
      s.climb_mps = *rc::gen::inRange(-20, 25) / 10.0;
      s.headwind_mps = *rc::gen::inRange(-50, 50) / 10.0;
    }
    segments.push_back(s);
    powers.push_back(predictor.segment_power_w(s, p));
    durations.push_back(s.duration_s);
  }
  Limits limits;
  limits.reserve_soc_fraction = *rc::gen::inRange(0, 50) / 100.0;
  limits.min_voltage_v = pack.series * *rc::gen::inRange(300, 380) / 100.0;
  limits.max_current_a = *rc::gen::arbitrary<bool>() ? std::numeric_limits<double>::infinity()
                                                     : pack.parallel * pack.cell_capacity_ah *
                                                           *rc::gen::inRange(5, 60) / 10.0;
  const double start = *rc::gen::inRange(50, 1001) / 1000.0;

  const OracleRun ref = fine_step_oracle(pack, powers, durations, start, limits, p);
  const Prediction fast = predictor.predict(segments, start, limits, p);
  RC_ASSERT(fast.completed == ref.completed);
  RC_ASSERT(std::abs(fast.end_t_s - ref.end_t_s) <= 0.02);
  RC_ASSERT(std::abs(fast.end_soc_fraction - ref.end_soc) <= 1e-7);
  RC_ASSERT(std::abs(fast.min_voltage_v - ref.min_voltage_v) <= 1e-6 * ref.min_voltage_v + 1e-6);
  RC_ASSERT(std::abs(fast.max_current_a - ref.max_current_a) <= 1e-6 * ref.max_current_a + 1e-6);
  for (std::size_t k = 0; k < kEventKindCount; ++k) {
    const auto& a = fast.events[k];
    const double b = ref.event_t_s[k];
    if (a && b >= 0.0) {
      RC_ASSERT(std::abs(a->t_s - b) <= 0.02);
    } else if (a || b >= 0.0) {
      // Only a threshold met at the very end of the plan may be in one run and not the other.
      RC_ASSERT(std::abs((a ? a->t_s : b) - fast.end_t_s) <= 0.02);
    }
  }
}

}  // namespace
}  // namespace haven::prognostics
