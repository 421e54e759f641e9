// bench-depends: prognostics core
// Energy prediction of a 30-minute plan, nominal + pessimistic (prognostics.md; goal < 20 us).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <benchmark/benchmark.h>

#include "haven/prognostics/aircraft.hpp"
#include "haven/prognostics/energy.hpp"

namespace {

using namespace haven::prognostics;

Aircraft s1000(BatteryForm form) {
  auto a = load_aircraft(HAVEN_SOURCE_DIR "/examples/s1000/aircraft.yaml");
  if (!a) std::abort();
  // A 30-minute plan is longer than the 6S2P pack lasts; fly it on a 6S4P pack so that the runs
  // complete (the events and their bisections are timed separately below).
  a->battery.pack.parallel = 4;
  if (form == BatteryForm::parametric) {
    // The Sierra 3S curve scaled to a 6S2P pack: voltages x2, energy of the cell pack.
    Aircraft b = *a;
    b.battery.form = BatteryForm::parametric;
    ParametricBattery p = sierra_2019_3s();
    p.v_l_v *= 2;
    p.mu_v *= 2;
    p.energy_j = Battery(a->battery).energy_j();
    p.resistance_ohm = 0.009;
    b.battery.parametric = p;
    return b;
  }
  return *a;
}

// A 30-minute survey-like plan: climb, 24 legs of cruise with changing wind, hovers, descent.
std::vector<Segment> plan_30_min() {
  std::vector<Segment> plan;
  Segment climb;
  climb.duration_s = 20;
  climb.climb_mps = 2;
  plan.push_back(climb);
  for (int i = 0; i < 24; ++i) {
    Segment leg;
    leg.duration_s = 60;
    leg.ground_speed_mps = 5;
    leg.headwind_mps = (i % 2 ? 3.0 : -3.0);
    leg.crosswind_mps = 1.5;
    plan.push_back(leg);
    Segment hover;
    hover.duration_s = 10;
    plan.push_back(hover);
  }
  Segment descent;
  descent.duration_s = 60;
  descent.climb_mps = -0.7;
  plan.push_back(descent);
  double total = 0;
  for (const Segment& s : plan) total += s.duration_s;
  Segment rest;  // pad to exactly 1800 s
  rest.duration_s = 1800 - total;
  plan.push_back(rest);
  return plan;
}

// The same plan cut into 1 s segments (what a planner stepping at 1 s would hand over).
std::vector<Segment> one_second_steps(const std::vector<Segment>& plan) {
  std::vector<Segment> out;
  for (const Segment& s : plan)
    for (double t = 0; t < s.duration_s - 1e-9; t += 1) {
      Segment piece = s;
      piece.duration_s = std::min(1.0, s.duration_s - t);
      out.push_back(piece);
    }
  return out;
}

void run(benchmark::State& state, BatteryForm form, bool steps, double max_step_s,
         bool small_pack = false, CellIntegration integration = CellIntegration::rk4) {
  Aircraft aircraft = s1000(form);
  if (small_pack) {
    aircraft.battery.pack.parallel = 2;
    aircraft.battery.parametric.energy_j /= 2;
  }
  const Predictor predictor = aircraft.predictor();
  const std::vector<Segment> legs = plan_30_min();
  const std::vector<Segment> plan = steps ? one_second_steps(legs) : legs;
  PredictOptions options;
  options.max_step_s = max_step_s;
  options.cell_integration = integration;
  const Limits nominal = aircraft.nominal_limits(), pessimistic = aircraft.pessimistic_limits();
  for (auto _ : state) {
    PredictionPair pair =
        predict_pair(predictor, plan, 1.0, nominal, pessimistic, aircraft.uncertainty, options);
    benchmark::DoNotOptimize(pair);
  }
  const PredictionPair pair =
      predict_pair(predictor, plan, 1.0, nominal, pessimistic, aircraft.uncertainty, options);
  // Accuracy against the same plan integrated at 0.1 s.
  PredictOptions fine = options;
  fine.max_step_s = 0.1;
  fine.cell_integration = CellIntegration::rk4;
  const PredictionPair reference =
      predict_pair(predictor, plan, 1.0, nominal, pessimistic, aircraft.uncertainty, fine);
  state.counters["soc_error_vs_0.1s"] = std::max(
      std::abs(pair.nominal.end_soc_fraction - reference.nominal.end_soc_fraction),
      std::abs(pair.pessimistic.end_soc_fraction - reference.pessimistic.end_soc_fraction));
  state.counters["events"] = static_cast<double>(pair.pessimistic.first_event.has_value() +
                                                 pair.nominal.first_event.has_value());
  state.counters["segments"] = static_cast<double>(plan.size());
  state.counters["soc_nominal_end"] = pair.nominal.end_soc_fraction;
  state.counters["soc_pessimistic_end"] = pair.pessimistic.end_soc_fraction;
}

void BM_Parametric_Legs(benchmark::State& s) { run(s, BatteryForm::parametric, false, 10); }
void BM_Parametric_1sSegments(benchmark::State& s) { run(s, BatteryForm::parametric, true, 10); }
void BM_CellPack_Legs_Rk4_10s(benchmark::State& s) { run(s, BatteryForm::cell_pack, false, 10); }
void BM_CellPack_Legs_Rk4_1s(benchmark::State& s) { run(s, BatteryForm::cell_pack, false, 1); }
void BM_CellPack_1sSegments(benchmark::State& s) { run(s, BatteryForm::cell_pack, true, 1); }
void BM_CellPack_Legs_Rk4_30s(benchmark::State& s) { run(s, BatteryForm::cell_pack, false, 30); }
void BM_CellPack_Legs_Rk4_60s(benchmark::State& s) { run(s, BatteryForm::cell_pack, false, 60); }
// The 6S2P pack of the example runs empty: events, bisections, the collapse near 0 %.
void BM_CellPack_Legs_Depleting(benchmark::State& s) {
  run(s, BatteryForm::cell_pack, false, 10, true, CellIntegration::piecewise);
}
// The default integration of the cell form (CellIntegration::piecewise).
void BM_CellPack_Legs_Piecewise(benchmark::State& s) {
  run(s, BatteryForm::cell_pack, false, 10, false, CellIntegration::piecewise);
}
void BM_CellPack_1sSegments_Piecewise(benchmark::State& s) {
  run(s, BatteryForm::cell_pack, true, 10, false, CellIntegration::piecewise);
}
BENCHMARK(BM_CellPack_Legs_Piecewise)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_1sSegments_Piecewise)->Unit(benchmark::kMicrosecond);
void BM_Parametric_Legs_Depleting(benchmark::State& s) {
  run(s, BatteryForm::parametric, false, 10, true);
}

BENCHMARK(BM_Parametric_Legs)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Parametric_1sSegments)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_Legs_Rk4_10s)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_Legs_Rk4_1s)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_1sSegments)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_Legs_Rk4_30s)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_Legs_Rk4_60s)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CellPack_Legs_Depleting)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Parametric_Legs_Depleting)->Unit(benchmark::kMicrosecond);

}  // namespace
