// The validator on plans of the planner over a real world (validation/detail/test_world.hpp),
// on plans made unsafe on purpose, and properties on random worlds.
#include "haven/validation/validate.hpp"

#include <algorithm>
#include <array>

#include <boost/geometry/algorithms/correct.hpp>
#include <boost/geometry/algorithms/covered_by.hpp>
#include <boost/geometry/algorithms/is_valid.hpp>
#include <boost/geometry/geometries/linestring.hpp>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/planning/detail/test_fixtures.hpp"
#include "haven/planning/output.hpp"
#include "haven/planning/predict.hpp"
#include "haven/planning/search.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/validation/detail/test_world.hpp"

namespace haven::validation {
namespace {

using planning::FaultLabel;
using planning::testing::Ids;

const prognostics::Aircraft& s1000() {
  static const prognostics::Aircraft a = [] {
    auto r =
        prognostics::load_aircraft(std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/aircraft.yaml");
    if (!r) throw std::runtime_error(r.error().message);
    return *r;
  }();
  return a;
}

struct Bench {
  fml::CompiledModel model = planning::testing::s1000_model();
  world::World world;
  planning::Mission mission;
  planning::State state;
  planning::Health health;
  planning::AircraftLimits limits = planning::limits_from_aircraft(s1000());
  planning::Options options;

  explicit Bench(world::WorldData data = testing::case_world()) {
    auto w = world::World::build(std::move(data));
    if (!w) throw std::runtime_error(w.error().details.format_all());
    world = std::move(*w);
    mission = planning::mission_from_plan(*world.find_plan("survey"), 1);
    state.position = {0, 0, 4};
    state.t_s = 1000;
    state.soc_fraction = 0.8;
    state.mode = "auto";
    state.tags_here = {"ad_allowed"};
    health.labels.assign(model.faults.size(), FaultLabel::good);
  }
  planning::Decision decide(bool with_checker = true) {
    planning::WorldAirspace air(world);
    return decide_in(air, with_checker);
  }
  // With an airspace the caller keeps across decisions (its routers cached), as on board.
  planning::Decision decide_in(const planning::WorldAirspace& air, bool with_checker = true) {
    planning::PrognosticsEnergy energy(s1000());
    if (with_checker)
      options.checker =
          make_checker(world, &s1000(), &model, &health, &state, options_for(s1000()));
    else
      options.checker = nullptr;
    return planning::decide({model, mission, state, health, air, energy, limits}, options);
  }
  Report check(const planning::Plan& p) {
    return validate(p, world, &s1000(), &model, &health, &state, options_for(s1000()));
  }
};

bool has_rule(const Report& r, const std::string& rule) {
  return std::any_of(r.violations.begin(), r.violations.end(),
                     [&](const Violation& v) { return v.rule == rule; });
}

std::string rules(const Report& r) {
  std::string s;
  for (const auto& v : r.violations) s += v.rule + " (" + v.detail + "); ";
  return s;
}

TEST(Validator, TheCaseStudyDivertOnTheRealWorldIsSafe) {
  Bench s;
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  auto d = s.decide(false);
  ASSERT_EQ(d.plan.terminal, planning::Terminal::divert) << d.plan.site;
  EXPECT_EQ(d.plan.site, "third");
  const auto r = s.check(d.plan);
  EXPECT_TRUE(r.ok()) << rules(r);
  EXPECT_GT(r.samples, 100u);
}

TEST(Validator, AnAirspaceKeptAcrossDecisionsAnswersAsAFreshOne) {
  // On board the airspace (and its routers) lives across cycles; however full its cache, each
  // decision must be the one a fresh airspace gives. Times and heights vary the keep-out sets.
  // Two more reserved volumes on the way to the pads, each reserved for a while later.
  auto data = testing::case_world();
  data.volumes.push_back(testing::volume("uas3", world::VolumeKind::reserved_other,
                                         testing::rect(150, 160, 350, 220), 0, 120, {5000, 5600}));
  data.volumes.push_back(testing::volume("uas4", world::VolumeKind::reserved_other,
                                         testing::rect(0, -140, 250, -110), 0, 120, {9000, 9600}));
  Bench s(std::move(data));
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  s.options.mode = planning::SearchMode::best;
  planning::AirspaceOptions tiny;
  tiny.max_cached_routers = 1;
  const planning::WorldAirspace kept(s.world), kept_tiny(s.world, tiny);
  for (int i = 0; i < 12; ++i) {
    s.state.t_s = std::array{1000.0, 4000.0, 8000.0}[i % 3];
    s.state.position = {10.0 * (i % 4), 20.0 * (i % 2), 4.0 + 6.0 * (i % 2)};
    const auto fresh = planning::plan_to_json(s.decide(), &s.world);
    EXPECT_EQ(planning::plan_to_json(s.decide_in(kept), &s.world), fresh) << i;
    EXPECT_EQ(planning::plan_to_json(s.decide_in(kept_tiny), &s.world), fresh) << i;
  }
}

TEST(Validator, RejectsALegThroughAReservedVolumeInItsWindow) {
  Bench s;
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  auto plan = s.decide().plan;
  ASSERT_GE(plan.steps.size(), 2u);
  // Detour through uas2 before the landing approach, at a plausible speed.
  planning::Step detour = plan.steps[plan.steps.size() - 2];
  detour.position = {-150, 300, 15};
  plan.steps.insert(plan.steps.end() - 2, detour);
  double t = plan.start_t_s;
  planning::Position prev = plan.start;
  for (auto& st : plan.steps) {
    t += std::max(
             std::hypot(st.position.east_m - prev.east_m, st.position.north_m - prev.north_m) / 4.0,
             std::abs(st.position.alt_amsl_m - prev.alt_amsl_m) / 1.0) +
         1;
    st.t_s = t;
    prev = st.position;
  }
  const auto r = s.check(plan);
  EXPECT_TRUE(has_rule(r, "reserved_volume")) << rules(r);
  // Outside its window the same detour does not touch it.
  auto data = testing::case_world();
  data.volumes[1].window = {0, 500};
  Bench later(std::move(data));
  later.health = s.health;
  EXPECT_FALSE(has_rule(later.check(plan), "reserved_volume"));
}

// A volume is its polygon, not its box, and not the hull of a leg's ends: a leg through a
// triangle's box beside the triangle is clear of it, a leg inside the triangle is not, and a leg
// between the two arms of an L-shaped own volume leaves it across the notch.
TEST(Validator, AVolumeIsItsPolygonNotItsBoxNorALegsEnds) {
  const core::LocalFrame frame(testing::kOrigin);
  auto outline = [&](std::vector<std::pair<double, double>> points) {
    world::Footprint fp;
    fp.shape = world::Shape::polygon;
    for (auto [x, y] : points) fp.ring.push_back(frame.to_latlon(x, y));
    return fp;
  };
  world::WorldData data;
  data.name = "shapes";
  data.origin = testing::kOrigin;
  data.terrain.flat_elevation_amsl_m = 0;
  data.datum.home_amsl_m = 0;
  data.volumes.push_back(testing::volume(
      "own", world::VolumeKind::own_operating,
      outline({{0, 0}, {200, 0}, {200, 50}, {50, 50}, {50, 200}, {0, 200}}), 0, 40));
  data.volumes.push_back(testing::volume("triangle", world::VolumeKind::reserved_other,
                                         outline({{100, 100}, {200, 100}, {200, 200}}), 0, 40));
  auto built = world::World::build(std::move(data));
  ASSERT_TRUE(built) << built.error().details.format_all();
  const world::World& world = *built;
  // Legs at 10 m through `points`, flown by `schema` (DA: an emergency, outside the own volume
  // allowed).
  auto check = [&](std::vector<planning::Position> points, const std::string& schema) {
    planning::Plan plan;
    plan.terminal = planning::Terminal::mission_complete;
    plan.start = points.front();
    plan.start_t_s = 0;
    plan.start_soc = plan.start_soc_pessimistic = 0.9;
    for (std::size_t i = 1; i < points.size(); ++i) {
      const planning::Position& from = points[i - 1];
      const planning::Position& to = points[i];
      planning::Step step;
      step.kind = planning::StepKind::go_to;
      step.schema = schema;
      step.label = "leg";
      step.position = to;
      step.t_s = (plan.steps.empty() ? 0.0 : plan.steps.back().t_s) +
                 std::hypot(to.east_m - from.east_m, to.north_m - from.north_m) / 4.0 + 1.0;
      step.soc_fraction = step.soc_pessimistic = 0.9;
      plan.steps.push_back(step);
    }
    return validate(plan, world, nullptr, nullptr, nullptr, nullptr);
  };
  // In the triangle's box, above its diagonal y = x.
  const auto beside = check({{60, 150, 10}, {105, 150, 10}, {150, 195, 10}}, "DA");
  EXPECT_FALSE(has_rule(beside, "reserved_volume")) << rules(beside);
  // Into the triangle, then a leg wholly inside it (a plan is not held to a volume it starts in).
  const auto inside = check({{150, 60, 10}, {150, 110, 10}, {190, 150, 10}}, "DA");
  EXPECT_TRUE(has_rule(inside, "reserved_volume")) << rules(inside);
  ASSERT_FALSE(inside.violations.empty());
  const auto into_only =
      check({{150, 60, 10}, {150, 90, 10}, {150, 110, 10}, {190, 150, 10}}, "DA");
  EXPECT_TRUE(std::any_of(into_only.violations.begin(), into_only.violations.end(),
                          [](const Violation& v) { return v.step == 2; }))
      << rules(into_only);
  const auto across_notch = check({{25, 150, 10}, {150, 25, 10}}, "FP");
  EXPECT_TRUE(has_rule(across_notch, "own_volume")) << rules(across_notch);
  const auto along_arm = check({{10, 25, 10}, {190, 25, 10}}, "FP");
  EXPECT_TRUE(along_arm.ok()) << rules(along_arm);
}

TEST(Validator, RejectsTooLittleCharge) {
  Bench s;
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  auto plan = s.decide().plan;
  plan.start_soc = plan.start_soc_pessimistic = 0.22;
  const auto r = s.check(plan);
  EXPECT_TRUE(has_rule(r, "soc_reserve") || has_rule(r, "landing_reserve")) << rules(r);
  // The planner's checker (its battery model built once) finds what `validate` finds, for this
  // plan and for the plan as it was, asked in turn.
  const auto checker =
      make_checker(s.world, &s1000(), &s.model, &s.health, &s.state, options_for(s1000()));
  auto as_rejections = [](const Report& report) {
    std::vector<std::string> out;
    for (const auto& v : report.violations) out.push_back(v.rule + ": " + v.detail);
    return out;
  };
  auto checked = [&](const planning::Plan& p) {
    std::vector<std::string> out;
    for (const auto& v : checker(p)) out.push_back(v.check + ": " + v.detail);
    return out;
  };
  EXPECT_EQ(checked(plan), as_rejections(r));
  const auto original = s.decide().plan;
  EXPECT_TRUE(checked(original).empty());
  EXPECT_EQ(checked(plan), as_rejections(r));
}

TEST(Validator, RejectsFlyingBelowTheMinimumHeight) {
  Bench s;
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  auto plan = s.decide().plan;
  ASSERT_GE(plan.steps.size(), 3u);
  plan.steps[1].position.alt_amsl_m = 4;  // the leg after the climb out, back down to 4 m
  const auto r = s.check(plan);
  EXPECT_TRUE(has_rule(r, "min_agl")) << rules(r);
}

// A hand-made divert plan from `start` at t = 1000 s with 80 % charge; the steps are the test's.
planning::Plan divert_plan(std::string site, planning::Position start) {
  planning::Plan plan;
  plan.terminal = planning::Terminal::divert;
  plan.site = std::move(site);
  plan.start = start;
  plan.start_t_s = 1000;
  plan.start_soc = plan.start_soc_pessimistic = 0.8;
  return plan;
}

planning::Step step(planning::StepKind kind, double x, double y, double z, double t_s) {
  planning::Step st;
  st.kind = kind;
  st.schema = "DA";
  st.position = {x, y, z};
  st.t_s = t_s;
  st.emergency = true;
  return st;
}

TEST(Validator, RejectsAFenceCrossingWithoutItsFunction) {
  Bench s;
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  planning::Plan plan = divert_plan("south", {0, 0, 15});
  plan.steps = {step(planning::StepKind::go_to, 100, -150, 15, 1100),
                step(planning::StepKind::land, 100, -150, 0, 1120)};
  auto r = s.check(plan);
  EXPECT_TRUE(has_rule(r, "fence")) << rules(r);
  // With the LIDAR working the same crossing is allowed.
  s.health.labels[Ids::lidar] = FaultLabel::good;
  r = s.check(plan);
  EXPECT_FALSE(has_rule(r, "fence")) << rules(r);
}

// The validator decides per leg which fences cannot matter (an inclusion covering the leg, an
// exclusion far from it); a leg whose two ends are inside a U-shaped inclusion fence but which
// crosses the gap between its arms must still be caught, sample by sample.
TEST(Validator, ALegLeavingANonConvexInclusionFenceBetweenTwoInsidePointsIsAViolation) {
  auto data = testing::case_world({.fence = false, .others = false});
  const core::LocalFrame f(testing::kOrigin);
  world::Geofence u;
  u.id = "u_field";
  u.inclusion = true;
  u.footprint.shape = world::Shape::polygon;
  // Arms x -60..40 and 160..260, joined by the strip y -60..-20; the gap 40..160 north of it.
  for (auto [x, y] : {std::pair{-60.0, -60.0},
                      {260.0, -60.0},
                      {260.0, 200.0},
                      {160.0, 200.0},
                      {160.0, -20.0},
                      {40.0, -20.0},
                      {40.0, 200.0},
                      {-60.0, 200.0}})
    u.footprint.ring.push_back(f.to_latlon(x, y));
  data.fences.push_back(u);
  Bench s(std::move(data));
  planning::Plan plan = divert_plan("third", {0, 100, 15});
  auto go = [](double x, double y, double t) {
    return step(planning::StepKind::go_to, x, y, 15, t);
  };
  plan.steps = {go(0, 150, 1020)};  // inside the west arm: no fence problem
  EXPECT_FALSE(has_rule(s.check(plan), "fence")) << rules(s.check(plan));
  plan.steps = {go(200, 100, 1100)};  // west arm to east arm straight across the gap
  const auto r = s.check(plan);
  EXPECT_TRUE(has_rule(r, "fence")) << rules(r);
  plan.steps = {go(0, -40, 1050), go(200, -40, 1120), go(200, 100, 1170)};  // round by the strip
  EXPECT_FALSE(has_rule(s.check(plan), "fence")) << rules(s.check(plan));
}

TEST(Validator, ParachuteIsAlwaysValid) {
  Bench s;
  planning::Plan p;
  p.terminal = planning::Terminal::parachute;
  EXPECT_TRUE(s.check(p).ok());
}

TEST(Validator, ALandingSiteInsideANoFlyZoneIsNeverChosen) {
  auto data = testing::case_world({false, false});
  data.volumes.push_back(testing::volume("nfz", world::VolumeKind::no_fly,
                                         testing::rect(50, -200, 150, -120), 0, 500,
                                         {5000, 6000}));  // not even active now
  Bench s(std::move(data));
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  auto d = s.decide();
  EXPECT_EQ(d.plan.terminal, planning::Terminal::divert);
  EXPECT_NE(d.plan.site, "south");
}

// --- properties on random worlds --------------------------------------------------------------

world::WorldData random_world() {
  auto d = testing::case_world({*rc::gen::arbitrary<bool>(), false});
  const int n = *rc::gen::inRange(0, 5);
  for (int i = 0; i < n; ++i) {
    const double x = *rc::gen::inRange(-400, 500), y = *rc::gen::inRange(-300, 400);
    const double w = *rc::gen::inRange(10, 200), h = *rc::gen::inRange(10, 200);
    const double t0 = *rc::gen::inRange(0, 1500);
    d.volumes.push_back(testing::volume("r" + std::to_string(i), world::VolumeKind::reserved_other,
                                        testing::rect(x, y, x + w, y + h), 0, 120,
                                        {t0, t0 + *rc::gen::inRange(50, 2000)}));
  }
  const int sites = *rc::gen::inRange(0, 3);
  for (int i = 0; i < sites; ++i)
    d.sites.push_back(testing::site("s" + std::to_string(i), *rc::gen::inRange(-500, 600),
                                    *rc::gen::inRange(-400, 500)));
  return d;
}

// A random charge and start, often below the height floor (a climb out first).
void random_start(Bench& s) {
  s.state.soc_fraction = *rc::gen::inRange(15, 95) / 100.0;
  s.state.position = {static_cast<double>(*rc::gen::inRange(-40, 240)),
                      static_cast<double>(*rc::gen::inRange(-40, 140)),
                      static_cast<double>(*rc::gen::inRange(1, 30))};
}

RC_GTEST_PROP(ValidatorProperty, EveryPlanThePlannerEmitsPassesTheValidator, ()) {
  Bench s(random_world());
  random_start(s);
  if (*rc::gen::arbitrary<bool>()) s.health.labels[Ids::lidar] = FaultLabel::bad;
  s.options.mode =
      *rc::gen::arbitrary<bool>() ? planning::SearchMode::best : planning::SearchMode::first;
  const auto d = s.decide(true);
  RC_ASSERT(d.plan.validated);
  const auto r = s.check(d.plan);
  RC_ASSERT(r.ok());
}

RC_GTEST_PROP(ValidatorProperty, ThePlannerAndTheValidatorAgreeWithoutTheChecker, ()) {
  Bench s(random_world());
  s.state.soc_fraction = *rc::gen::inRange(15, 95) / 100.0;
  if (*rc::gen::arbitrary<bool>()) s.health.labels[Ids::lidar] = FaultLabel::bad;
  const auto d = s.decide(false);
  const auto r = s.check(d.plan);
  RC_ASSERT(r.ok());
}

// Healthy, LIDAR BAD, or the case study's altitude ambiguity (LIDAR / baro / GPS suspect).
void random_health(Bench& s) {
  switch (*rc::gen::inRange(0, 3)) {
    case 0: s.health.labels[Ids::lidar] = FaultLabel::bad; break;
    case 1:
      for (auto f : {Ids::lidar, Ids::baro, Ids::gps}) s.health.labels[f] = FaultLabel::suspect;
      s.health.groups = {{{Ids::lidar, Ids::baro, Ids::gps}, {"altitude_check"}}};
      break;
    default: break;
  }
}

// Best mode without a trace skips what cannot beat the best plan so far, by bounds on the
// energy model (PrognosticsEnergy here) and the routes: the plan must be the traced search's.
RC_GTEST_PROP(ValidatorProperty, BestWithoutATraceFindsTheTracedSearchsPlan, ()) {
  Bench s(random_world());
  s.state.soc_fraction = *rc::gen::inRange(15, 95) / 100.0;
  random_health(s);
  s.options.mode = planning::SearchMode::best;
  const auto traced = s.decide(true);
  s.options.trace_cap = 0;
  const auto lean = s.decide(true);
  RC_ASSERT(lean.status == traced.status);
  RC_ASSERT(planning::testing::same_plan(lean.plan, traced.plan));
}

RC_GTEST_PROP(ValidatorProperty, TheSearchAnswersWithinItsBudget, ()) {
  Bench s(random_world());
  s.health.labels[Ids::lidar] = FaultLabel::bad;
  s.options.budget.max_nodes = *rc::gen::inRange<std::size_t>(1, 40);
  s.options.mode =
      *rc::gen::arbitrary<bool>() ? planning::SearchMode::best : planning::SearchMode::first;
  const auto d = s.decide(true);
  RC_ASSERT(d.trace.expanded <= s.options.budget.max_nodes);
  RC_ASSERT(d.plan.validated);
}

// Best mode's exact figures of a candidate come from its flight in the pessimistic corner alone
// (planning::pessimistic_end), and its full prediction replays that flight's pessimistic halves:
// for every candidate of every schema at the start (below the height floor half the time, so
// that the climb out is flown, memoised and read), the pessimistic flight ends where a passing
// prediction ends, and the prediction with the replayed halves is the one without, bit for bit.
// The prognostics model, counting how often `fly` runs both halves.
class CountingEnergy final : public planning::EnergyModel {
 public:
  explicit CountingEnergy(const planning::EnergyModel& inner) : inner_(inner) {}
  planning::SegmentEnergy fly(const planning::Battery& start, double horizontal_m, double speed_mps,
                              double climb_m, double vertical_rate_mps,
                              double hover_s) const override {
    ++both_halves;
    return inner_.fly(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
  }
  double min_soc_for_distance(double distance_m, double max_speed_mps) const override {
    return inner_.min_soc_for_distance(distance_m, max_speed_mps);
  }
  planning::PessimisticSegment fly_pessimistic(const planning::Battery& start, double horizontal_m,
                                               double speed_mps, double climb_m,
                                               double vertical_rate_mps,
                                               double hover_s) const override {
    return inner_.fly_pessimistic(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps,
                                  hover_s);
  }
  planning::SegmentEnergy fly_with(const planning::Battery& start, double horizontal_m,
                                   double speed_mps, double climb_m, double vertical_rate_mps,
                                   double hover_s,
                                   const planning::PessimisticSegment& pessimistic) const override {
    return inner_.fly_with(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s,
                           pessimistic);
  }
  mutable int both_halves = 0;

 private:
  const planning::EnergyModel& inner_;
};

RC_GTEST_PROP(ValidatorProperty, APessimisticFlightEndsWhereItsPredictionEnds, ()) {
  Bench s(random_world());
  random_start(s);
  random_health(s);
  const planning::WorldAirspace air(s.world);
  const planning::PrognosticsEnergy prognostics(s1000());
  const CountingEnergy energy(prognostics);
  const planning::Problem problem{s.model, s.mission, s.state, s.health, air, energy, s.limits};
  const planning::Context ctx{s.model, s.mission, air, energy, s.limits, s.options};
  const planning::Node root = planning::root_node(problem);
  int passed = 0;
  const planning::SchemaSet schemas = planning::table1_schemas();
  for (const auto& schema : schemas.schemas()) {
    planning::ClimbOutMemo memo;  // one per node's expansion, as in the search
    schema->expand(ctx, root, [&](planning::Candidate&& c) {
      if (c.not_applicable) return false;
      planning::PessimisticTape tape;
      const auto end = planning::pessimistic_end(ctx, root, c.outcome, &memo, &tape);
      planning::ClimbOutMemo memo_copy = memo;
      const auto plain = planning::predict_forward(ctx, root, c.outcome, schema->name(), &memo);
      energy.both_halves = 0;
      const auto replayed =
          planning::predict_forward(ctx, root, c.outcome, schema->name(), &memo_copy, &tape);
      RC_ASSERT(energy.both_halves == 0);  // every segment's pessimistic half was replayed
      RC_ASSERT(plain.has_value() == replayed.has_value());
      if (!plain) {
        RC_ASSERT(plain.error().check == replayed.error().check);
        RC_ASSERT(plain.error().detail == replayed.error().detail);
        RC_ASSERT(plain.error().t_s == replayed.error().t_s);
        return false;
      }
      ++passed;
      RC_ASSERT(end.has_value());
      RC_ASSERT(end->t_s == plain->node.state.t_s);
      RC_ASSERT(end->soc_pessimistic == plain->node.battery.soc_pessimistic);
      RC_ASSERT(replayed->node.battery == plain->node.battery);
      RC_ASSERT(replayed->node.state.t_s == plain->node.state.t_s);
      RC_ASSERT(replayed->steps.size() == plain->steps.size());
      for (std::size_t i = 0; i < plain->steps.size(); ++i) {
        RC_ASSERT(replayed->steps[i].t_s == plain->steps[i].t_s);
        RC_ASSERT(replayed->steps[i].soc_fraction == plain->steps[i].soc_fraction);
        RC_ASSERT(replayed->steps[i].soc_pessimistic == plain->steps[i].soc_pessimistic);
      }
      return false;
    });
  }
  RC_CLASSIFY(passed > 0, "a candidate passed");
}

// The landing's hover allowance and best mode's exact margins ask the energy model for the
// pessimistic corner alone; the prognostics model answers with its pessimistic run only, which
// must be `fly`'s, bit for bit, charge and duration: legs level, climbing, descending, vertical,
// hovering or not, and empty (a nominal run in its place fails it).
RC_GTEST_PROP(ValidatorProperty, ThePessimisticCornerAloneIsFlys, ()) {
  const planning::PrognosticsEnergy energy(s1000());
  const planning::Battery start{*rc::gen::inRange(0, 1001) / 1000.0,
                                *rc::gen::inRange(0, 1001) / 1000.0};
  const double horizontal_m = *rc::gen::element(0.0, 1e-10, 3.0, 120.0, 900.0);
  const double speed_mps = *rc::gen::element(0.0, 2.5, 5.0, 12.0);
  const double climb_m = *rc::gen::element(0.0, 4.0, -4.0, 30.0, -30.0);
  const double vertical_rate_mps = *rc::gen::element(0.0, 1.0, 2.5);
  const double hover_s = *rc::gen::element(0.0, -1.0, 0.5, 10.0, 90.0, 600.0, 5000.0);
  const auto alone =
      energy.fly_pessimistic(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
  const auto both = energy.fly(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
  RC_ASSERT(alone.soc_pessimistic == both.end.soc_pessimistic);
  RC_ASSERT(alone.duration_s == both.duration_s);
}

// The per-leg shortcut for inclusion fences: a segment with both ends covered that
// detail::clear_of_edges finds clear of every edge must be covered, by Boost's own relate (the
// oracle), on random non-convex polygons with holes, with ends that are often the polygon's
// vertices or points of its edges (the touching cases the error bound must leave to Boost).
RC_GTEST_PROP(ValidatorProperty, ASegmentClearOfEveryEdgeBetweenCoveredEndsIsCovered, ()) {
  namespace bg = boost::geometry;
  auto star = [](int k, double r_min, double r_max) {
    std::vector<double> angles;
    for (int i = 0; i < k; ++i) angles.push_back(*rc::gen::inRange(0, 3600) / 3600.0 * 2 * M_PI);
    std::sort(angles.begin(), angles.end());
    angles.erase(std::unique(angles.begin(), angles.end()), angles.end());
    std::vector<world::Point2> ring;
    for (double a : angles) {
      const double r = r_min + (r_max - r_min) * (*rc::gen::inRange(0, 1000) / 1000.0);
      ring.push_back({r * std::cos(a), r * std::sin(a)});
    }
    return ring;
  };
  world::Polygon2 poly;
  const auto outer = star(*rc::gen::inRange(3, 13), 40.0, 100.0);
  RC_PRE(outer.size() >= 3u);
  for (const auto& p : outer) poly.outer().push_back(p);
  if (*rc::gen::arbitrary<bool>()) {
    poly.inners().emplace_back();
    for (const auto& p : star(*rc::gen::inRange(3, 8), 5.0, 19.0)) poly.inners()[0].push_back(p);
    RC_PRE(poly.inners()[0].size() >= 3u);
  }
  bg::correct(poly);
  RC_PRE(bg::is_valid(poly));  // a hole poking out of a thin star is no polygon
  std::vector<world::Point2> corners(poly.outer().begin(), poly.outer().end());
  for (const auto& inner : poly.inners()) corners.insert(corners.end(), inner.begin(), inner.end());
  auto point = [&] {
    switch (*rc::gen::inRange(0, 6)) {
      case 0: return corners[*rc::gen::inRange<std::size_t>(0, corners.size())];
      case 1: {  // on an edge
        const std::size_t i = *rc::gen::inRange<std::size_t>(0, poly.outer().size() - 1);
        const double t = *rc::gen::inRange(0, 1000) / 1000.0;
        const auto& c = poly.outer()[i];
        const auto& d = poly.outer()[i + 1];
        return world::Point2{c.x() + (d.x() - c.x()) * t, c.y() + (d.y() - c.y()) * t};
      }
      case 2:
      case 3: {  // near the middle, where segments often stay inside (or cross a hole)
        const double r = *rc::gen::inRange(0, 300) / 10.0;
        const double a = *rc::gen::inRange(0, 3600) / 3600.0 * 2 * M_PI;
        return world::Point2{r * std::cos(a), r * std::sin(a)};
      }
      default:
        return world::Point2{*rc::gen::inRange(-1000, 1000) / 10.0,
                             *rc::gen::inRange(-1000, 1000) / 10.0};
    }
  };
  const world::Point2 a = point(), b = point();
  RC_PRE(bg::covered_by(a, poly) && bg::covered_by(b, poly));
  const bool clear = detail::clear_of_edges(a, b, poly);
  RC_TAG(clear ? "clear" : "touches or crosses");
  if (clear) RC_ASSERT(bg::covered_by(bg::model::linestring<world::Point2>{a, b}, poly));
}

}  // namespace
}  // namespace haven::validation
