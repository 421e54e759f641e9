// Schema-by-schema and search tests over the toy airspace (detail/test_fixtures.hpp): a
// miniature of the paper's Section 6 with the same structure — survey at 4 m AGL inside the own
// volume, a south pad behind a fence that needs precision altitude, a north-west pad inside
// another aircraft's volume, a third pad farther away.
#include <algorithm>
#include <functional>
#include <string>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/planning/capabilities.hpp"
#include "haven/planning/detail/test_fixtures.hpp"
#include "haven/planning/predict.hpp"
#include "haven/planning/search.hpp"
#include "haven/planning/world_adapter.hpp"

namespace haven::planning {
namespace {

using testing::Ids;

struct Case {
  fml::CompiledModel model = testing::s1000_model();
  testing::ToyAirspace air;
  ConstantPowerEnergy energy{1500, 1.2e6, 9.5};
  AircraftLimits limits;
  Mission mission;
  State state;
  Health health;
  Options options;

  Case() {
    air.own.push_back({"own", -50, 250, -50, 150, 0, 40});
    air.fences.push_back(
        {"south_fence", -400, 600, -100, -80, 0, 500, -INFINITY, INFINITY, "precision_altitude"});
    air.foreign.push_back({"uas2", -300, -50, 160, 400, 0, 120});
    air.sites.push_back({"south", {100, -150, 0}, 0, true, ""});
    air.sites.push_back({"northwest", {-150, 250, 0}, 0, true, ""});
    air.sites.push_back({"third", {400, 300, 0}, 0, true, ""});
    mission.id = "survey";
    mission.allow_shortcuts = false;
    mission.survey_functions = {"survey"};
    const double xs[] = {0, 200, 200, 0, 0, 200};
    const double ys[] = {0, 0, 40, 40, 80, 80};
    for (int i = 0; i < 6; ++i) {
      Waypoint w;
      w.id = "w" + std::to_string(i + 1);
      w.position = {xs[i], ys[i], 4};
      w.speed_mps = 3;
      w.survey = true;
      w.ad_allowed = i % 2 == 0;
      mission.waypoints.push_back(w);
    }
    mission.waypoints.erase(mission.waypoints.begin());  // the aircraft is at w1
    state.position = {0, 0, 4};
    state.ground_speed_mps = 0.5;
    state.t_s = 1000;
    state.soc_fraction = 0.8;
    state.mode = "auto";
    state.tags_here = {"ad_allowed"};
    health.labels.assign(model.faults.size(), FaultLabel::good);
  }
  void lidar_bad() { health.labels[Ids::lidar] = FaultLabel::bad; }
  void ambiguity() {
    for (auto f : {Ids::lidar, Ids::baro, Ids::gps}) health.labels[f] = FaultLabel::suspect;
    health.groups = {{{Ids::lidar, Ids::baro, Ids::gps}, {"altitude_check"}}};
  }
  Problem problem() const { return {model, mission, state, health, air, energy, limits}; }
  Decision decide() const { return planning::decide(problem(), options); }
  Context ctx() const { return {model, mission, air, energy, limits, options}; }
};

std::vector<const TraceNode*> nodes_of(const Trace& t, std::string_view schema) {
  std::vector<const TraceNode*> out;
  for (const auto& n : t.nodes)
    if (n.schema == schema) out.push_back(&n);
  return out;
}

const TraceNode* node_with(const Trace& t, std::string_view schema, std::string_view key,
                           std::string_view value) {
  for (const auto& n : t.nodes)
    if (n.schema == schema) {
      auto it = n.args.find(std::string(key));
      if (it != n.args.end() && it->second == value) return &n;
    }
  return nullptr;
}

// --- capabilities ---------------------------------------------------------------------------

TEST(Capabilities, LidarBadLosesPrecisionAltitudeAndSurveyAndRaisesTheFloor) {
  Case c;
  c.lidar_bad();
  auto caps = get_ac_capabilities(c.model, c.state, c.health);
  EXPECT_FALSE(caps.has(c.model.function_index("precision_altitude")));
  EXPECT_FALSE(caps.has(c.model.function_index("survey")));
  EXPECT_TRUE(caps.has(c.model.function_index("altitude")));  // any-gate: baro and GPS remain
  EXPECT_TRUE(caps.has(c.model.function_index("navigation")));
  EXPECT_DOUBLE_EQ(caps.min_of("alt_agl_m"), 9.144);
}

TEST(Capabilities, AmbiguityIsTheWorstCaseOverItsMembers) {
  Case c;
  c.ambiguity();
  auto caps = get_ac_capabilities(c.model, c.state, c.health);
  EXPECT_FALSE(caps.has(c.model.function_index("precision_altitude")));
  EXPECT_FALSE(caps.has(c.model.function_index("baro_altitude")));
  EXPECT_FALSE(caps.has(c.model.function_index("gps_altitude")));
  EXPECT_FALSE(caps.has(c.model.function_index("altitude")));  // every member assumed at once
  EXPECT_DOUBLE_EQ(caps.min_of("alt_agl_m"), 9.144);
  const auto& group = c.health.groups[0];
  const auto outcomes = member_outcomes(c.model, c.health, group, c.state);
  EXPECT_TRUE(impacts_differ(group, outcomes));
  EXPECT_EQ(worst_member(group, outcomes), Ids::lidar);
}

TEST(Capabilities, RecoveryRestoresItsFunctionsAndLiftsTheImpact) {
  Case c;
  c.model = testing::s1000_model(true);
  c.lidar_bad();
  c.state.recoveries_used = {"backup_lidar"};
  auto caps = get_ac_capabilities(c.model, c.state, c.health);
  EXPECT_TRUE(caps.has(c.model.function_index("survey")));
  EXPECT_EQ(caps.min_of("alt_agl_m"), -std::numeric_limits<double>::infinity());
}

TEST(Capabilities, OrGateNeedsAllChildrenLost) {
  Case c;
  c.health.labels[Ids::battery] = FaultLabel::bad;
  auto caps = get_ac_capabilities(c.model, c.state, c.health);
  EXPECT_FALSE(caps.has(c.model.function_index("main_power")));
  EXPECT_TRUE(caps.has(c.model.function_index("propulsion")));
  EXPECT_DOUBLE_EQ(caps.max_of("climb_rate_mps"), 1.0);
}

// --- each schema alone ------------------------------------------------------------------------

struct Expanded {
  std::vector<Candidate> candidates;
};

Expanded expand(const Case& c, const Schema& s, const Node& node) {
  Expanded e;
  auto ctx = c.ctx();
  s.expand(ctx, node, [&](Candidate&& cand) {
    e.candidates.push_back(std::move(cand));
    return false;
  });
  return e;
}

TEST(Schema, DoneAppliesOnlyWhenNoWaypointRemains) {
  Case c;
  auto s = make_done_schema();
  auto root = root_node(c.problem());
  auto e = expand(c, *s, root);
  ASSERT_EQ(e.candidates.size(), 1u);
  ASSERT_TRUE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "waypoints_remain");
  root.next = c.mission.waypoints.size();
  e = expand(c, *s, root);
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].outcome.terminal, Terminal::mission_complete);
}

TEST(Schema, FollowPlanNeedsTheSurveyFunctions) {
  Case c;
  auto s = make_follow_plan_schema();
  auto e = expand(c, *s, root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].args.at("waypoint"), "w2");
  c.lidar_bad();
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_TRUE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "requires_function");
  EXPECT_NE(e.candidates[0].not_applicable->detail.find("survey"), std::string::npos);
}

TEST(Schema, ActiveDiagnosisNeedsADifferingGroupAndItsConditions) {
  Case c;
  auto s = make_active_diagnosis_schema();
  auto e = expand(c, *s, root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "no_ambiguity");
  c.ambiguity();
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  ASSERT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].args.at("procedure"), "altitude_check");
  EXPECT_EQ(e.candidates[0].args.at("at"), "here");
  EXPECT_EQ(e.candidates[0].args.at("worst_outcome"), "autopilot.lidar.stuck");
  ASSERT_TRUE(e.candidates[0].outcome.health);
  EXPECT_EQ(e.candidates[0].outcome.health->labels[Ids::lidar], FaultLabel::bad);
  EXPECT_EQ(e.candidates[0].outcome.health->labels[Ids::baro], FaultLabel::good);
  // Not tagged here: the first upcoming ad_allowed waypoint (w3) is chosen.
  c.state.tags_here.clear();
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].args.at("at"), "w3");
  // Too low everywhere: the procedure needs alt_agl_m ≥ 2.
  for (auto& w : c.mission.waypoints) w.position.alt_amsl_m = 1;
  c.state.position.alt_amsl_m = 1;
  c.state.tags_here = {"ad_allowed"};
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_TRUE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "conditions");
  // Flown twice already (the default limit when the model sets none).
  c = Case();
  c.ambiguity();
  c.state.procedures_flown["altitude_check"] = 2;
  e = expand(c, *s, root_node(c.problem()));
  EXPECT_EQ(e.candidates[0].not_applicable->check, "repetition");
}

// Without a trace (trace_cap 0) the schemas make no reasons and no arguments: a candidate that
// does not apply still says so, with an empty reason; the same candidates come, in the same
// order, with the same outcomes.
TEST(Schema, WithoutATraceCandidatesComeWithoutReasonsOrArguments) {
  for (const bool ambiguity : {false, true}) {
    Case c;
    if (ambiguity)
      c.ambiguity();
    else
      c.lidar_bad();
    const auto root = root_node(c.problem());
    const SchemaSet set = table1_schemas();
    for (const auto& s : set.schemas()) {
      const auto traced = expand(c, *s, root);
      Case quiet = c;
      quiet.options.trace_cap = 0;
      const auto untraced = expand(quiet, *s, root);
      ASSERT_EQ(traced.candidates.size(), untraced.candidates.size()) << s->name();
      for (std::size_t i = 0; i < traced.candidates.size(); ++i) {
        const auto& a = traced.candidates[i];
        const auto& b = untraced.candidates[i];
        ASSERT_EQ(a.not_applicable.has_value(), b.not_applicable.has_value()) << s->name();
        if (a.not_applicable) {
          EXPECT_FALSE(a.not_applicable->check.empty()) << s->name();
          EXPECT_TRUE(b.not_applicable->check.empty() && b.not_applicable->detail.empty());
        }
        EXPECT_TRUE(b.args.empty()) << s->name();
        EXPECT_EQ(a.outcome.actions.size(), b.outcome.actions.size()) << s->name();
        EXPECT_EQ(a.outcome.terminal, b.outcome.terminal) << s->name();
        EXPECT_EQ(a.outcome.site, b.outcome.site) << s->name();
        EXPECT_EQ(a.outcome.route, b.outcome.route) << s->name();
        EXPECT_EQ(a.outcome.procedure, b.outcome.procedure) << s->name();
      }
    }
  }
}

TEST(Schema, ActiveDiagnosisIsNotOfferedWhenMembersLeaveTheSameCapabilities) {
  Case c;
  c.model.fault_functions[Ids::baro] = c.model.fault_functions[Ids::gps] = {{}, {}};
  c.model.functions[1].implemented_by.clear();
  c.model.functions[2].implemented_by.clear();
  for (auto f : {Ids::baro, Ids::gps}) c.health.labels[f] = FaultLabel::suspect;
  c.health.groups = {{{Ids::baro, Ids::gps}, {"altitude_check"}}};
  auto e = expand(c, *make_active_diagnosis_schema(), root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "same_impacts");
}

TEST(Schema, ReconfigureNeedsATriggerAndRunsOnce) {
  Case c;
  auto s = make_reconfigure_schema();
  auto e = expand(c, *s, root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "trigger");
  c.health.labels[Ids::battery] = FaultLabel::bad;
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].outcome.add_recoveries, std::vector<std::string>{"backup_battery"});
  c.state.recoveries_used = {"backup_battery"};
  e = expand(c, *s, root_node(c.problem()));
  EXPECT_EQ(e.candidates[0].not_applicable->check, "repetition");
  c.state.recoveries_used.clear();
  c.state.mode = "manual";
  e = expand(c, *s, root_node(c.problem()));
  EXPECT_EQ(e.candidates[0].not_applicable->check, "conditions");
}

TEST(Schema, ShortcutObeysProfileNoSkipAndTheFinalDestination) {
  Case c;
  auto s = make_shortcut_schema();
  auto e = expand(c, *s, root_node(c.problem()));
  EXPECT_EQ(e.candidates[0].not_applicable->check, "profile");
  c.mission.allow_shortcuts = true;
  e = expand(c, *s, root_node(c.problem()));
  ASSERT_FALSE(e.candidates[0].not_applicable);
  EXPECT_EQ(e.candidates[0].args.at("skip"), "w2");
  EXPECT_EQ(e.candidates[0].outcome.goals_lost, 1);
  c.mission.waypoints[0].no_skip = true;
  e = expand(c, *s, root_node(c.problem()));
  EXPECT_EQ(e.candidates[0].not_applicable->check, "no_skip");
  auto root = root_node(c.problem());
  root.next = c.mission.waypoints.size() - 1;
  e = expand(c, *s, root);
  EXPECT_EQ(e.candidates[0].not_applicable->check, "final");
}

TEST(Schema, DivertOffersEverySiteByDistanceAndSkipsUnusableOnes) {
  Case c;
  c.air.sites[0].usable = false;
  c.air.sites[0].unusable_reason = "inside no-fly zone nf";
  auto e = expand(c, *make_divert_schema(), root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 3u);
  EXPECT_EQ(e.candidates[0].args.at("site"), "south");
  EXPECT_EQ(e.candidates[0].not_applicable->check, "site_unusable");
  EXPECT_EQ(e.candidates[1].args.at("site"), "northwest");
  EXPECT_EQ(e.candidates[2].args.at("site"), "third");
  EXPECT_EQ(e.candidates[2].outcome.terminal, Terminal::divert);
}

TEST(Schema, DivertCutsSitesTheBatteryCannotReach) {
  Case c;
  c.state.soc_fraction = 0.21;
  auto e = expand(c, *make_divert_schema(), root_node(c.problem()));
  ASSERT_FALSE(e.candidates.empty());
  for (const auto& cand : e.candidates) {
    ASSERT_TRUE(cand.not_applicable);
    EXPECT_EQ(cand.not_applicable->check, "energy_to_land");
  }
}

TEST(Schema, LandNowAndParachuteActOnlyAtTheRoot) {
  EXPECT_TRUE(make_land_now_schema()->root_only());
  EXPECT_TRUE(make_parachute_schema()->root_only());
  EXPECT_FALSE(make_divert_schema()->root_only());
  Case c;
  auto e = expand(c, *make_land_now_schema(), root_node(c.problem()));
  ASSERT_GE(e.candidates.size(), 2u);
  EXPECT_EQ(e.candidates[0].args.at("spot"), "below");
  e = expand(c, *make_parachute_schema(), root_node(c.problem()));
  ASSERT_EQ(e.candidates.size(), 1u);
  EXPECT_EQ(e.candidates[0].outcome.terminal, Terminal::parachute);
  EXPECT_EQ(e.candidates[0].outcome.severity, 4);
}

TEST(SchemaSet, Table1OrderAndExtensionWithoutTouchingTheSearch) {
  auto set = table1_schemas();
  std::vector<std::string> names;
  for (const auto& s : set.schemas()) names.emplace_back(s->name());
  EXPECT_EQ(names, (std::vector<std::string>{"done", "FP", "AD", "R", "S", "DA", "LI", "P"}));
  // A user schema: loiter in place (a go_to to here), tried before DA.
  struct Loiter final : Schema {
    std::string_view name() const override { return "LOITER"; }
    void expand(const Context&, const Node& node,
                const std::function<bool(Candidate&&)>& emit) const override {
      Candidate c;
      Position up = node.state.position;
      up.alt_amsl_m = 12;
      c.outcome.actions.push_back({ActionKind::go_to, "hold", up, 0, false});
      c.outcome.terminal = Terminal::land_now;
      c.outcome.severity = 1;
      emit(std::move(c));
    }
  };
  set.insert_before("DA", std::make_unique<Loiter>());
  Case c;
  c.lidar_bad();
  auto d = decide(c.problem(), c.options, set);
  ASSERT_FALSE(d.plan.schemas.empty());
  EXPECT_EQ(d.plan.schemas.front(), "LOITER");
}

// --- forward prediction and checks --------------------------------------------------------------

TEST(Predict, LegThroughAnActiveReservedVolumeIsRejectedWithPlaceAndTime) {
  Case c;
  c.air.foreign.push_back({"uas3", 90, 110, -10, 10, 0, 100, 1000, 2000});
  auto root = root_node(c.problem());
  Outcome o;
  o.actions.push_back({ActionKind::go_to, "x", {200, 0, 4}, 2, false});
  auto ctx = c.ctx();
  auto p = predict_forward(ctx, root, o, "FP");
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().check, "reserved_volume");
  EXPECT_NEAR(p.error().where.east_m, 90, 1e-6);
  EXPECT_NEAR(p.error().t_s, 1000 + 90 / 2.0, 1e-6);
  // The same volume outside its window does not matter.
  c.air.foreign.back().t0 = 5000;
  c.air.foreign.back().t1 = 6000;
  EXPECT_TRUE(predict_forward(ctx, root, o, "FP"));
}

TEST(Predict, BelowTheFloorTheFirstLegClimbsOutStraightUp) {
  Case c;
  c.lidar_bad();
  auto root = root_node(c.problem());
  Outcome o;
  o.emergency = true;
  o.actions.push_back({ActionKind::go_to, "x", {100, 0, 15}, 0, false});
  auto ctx = c.ctx();
  auto p = predict_forward(ctx, root, o, "DA");
  ASSERT_TRUE(p) << p.error().check << ": " << p.error().detail;
  ASSERT_EQ(p->steps.size(), 2u);
  EXPECT_EQ(p->steps[0].label, "climb_out");
  EXPECT_DOUBLE_EQ(p->steps[0].position.east_m, 0);
  EXPECT_GE(p->steps[0].alt_agl_m, 9.144);
  // A survey leg back down to 4 m is still refused.
  Outcome low;
  low.actions.push_back({ActionKind::go_to, "w2", {200, 0, 4}, 3, true});
  auto q = predict_forward(ctx, root, low, "FP");
  ASSERT_FALSE(q);
  EXPECT_EQ(q.error().check, "min_agl");
}

// The search keeps one ClimbOutMemo per node expansion: every candidate after the first takes the
// climb out from it. The predictions must be the ones made without it, for both values of
// `emergency`, for a climb that is refused too; and the memo must really be what is read.
TEST(Predict, ACandidateTakingTheClimbOutFromTheMemoPredictsWhatItWouldWithout) {
  Case c;
  c.lidar_bad();
  auto root = root_node(c.problem());
  auto ctx = c.ctx();
  auto outcome = [](bool emergency, Position to) {
    Outcome o;
    o.emergency = emergency;
    o.actions.push_back({ActionKind::go_to, "x", to, 0, false});
    return o;
  };
  auto same = [](const std::expected<Prediction, Rejection>& a,
                 const std::expected<Prediction, Rejection>& b) {
    ASSERT_EQ(a.has_value(), b.has_value());
    if (!a) {
      EXPECT_EQ(a.error().check, b.error().check);
      EXPECT_EQ(a.error().detail, b.error().detail);
      EXPECT_EQ(a.error().t_s, b.error().t_s);
      return;
    }
    ASSERT_EQ(a->steps.size(), b->steps.size());
    for (std::size_t i = 0; i < a->steps.size(); ++i) {
      EXPECT_EQ(a->steps[i].label, b->steps[i].label);
      EXPECT_EQ(a->steps[i].position, b->steps[i].position);
      EXPECT_EQ(a->steps[i].t_s, b->steps[i].t_s);
      EXPECT_EQ(a->steps[i].soc_fraction, b->steps[i].soc_fraction);
      EXPECT_EQ(a->steps[i].soc_pessimistic, b->steps[i].soc_pessimistic);
    }
    EXPECT_EQ(a->polyline, b->polyline);
    EXPECT_EQ(a->node.battery, b->node.battery);
    EXPECT_EQ(a->node.state.t_s, b->node.state.t_s);
  };
  ClimbOutMemo memo;
  const std::vector<Outcome> candidates = {
      outcome(true, {100, 0, 15}), outcome(false, {100, 0, 15}), outcome(true, {0, 120, 20}),
      outcome(false, {-50, 30, 12})};
  for (const auto& o : candidates) {
    auto with = predict_forward(ctx, root, o, "DA", &memo);
    auto without = predict_forward(ctx, root, o, "DA");
    ASSERT_TRUE(without) << without.error().check;
    ASSERT_EQ(without->steps.front().label, "climb_out");
    same(with, without);
  }
  ASSERT_TRUE(memo.by_emergency[0] && memo.by_emergency[1]);
  // Read, not recomputed: a memo saying the climb ends elsewhere moves the candidate's step.
  ClimbOutMemo poisoned = memo;
  poisoned.by_emergency[1]->position.east_m += 7;
  auto moved = predict_forward(ctx, root, candidates[0], "DA", &poisoned);
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->steps.front().position.east_m, 7);
  // A refused climb (a foreign volume right above the start, active now) is refused from the
  // memo with the same rejection.
  c.air.foreign.push_back({"above", -5, 5, -5, 5, 6, 100, -1e9, 1e9});
  ClimbOutMemo refused;
  for (const auto& o : candidates) {
    auto with = predict_forward(ctx, root, o, "DA", &refused);
    auto without = predict_forward(ctx, root, o, "DA");
    ASSERT_FALSE(without);
    same(with, without);
  }
  ASSERT_TRUE(refused.by_emergency[1] && refused.by_emergency[1]->rejection);
}

TEST(Predict, OwnVolumeHoldsOutsideEmergencies) {
  Case c;
  auto root = root_node(c.problem());
  Outcome o;
  o.actions.push_back({ActionKind::go_to, "x", {400, 0, 10}, 0, false});
  auto ctx = c.ctx();
  auto p = predict_forward(ctx, root, o, "FP");
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().check, "own_volume");
  o.emergency = true;
  EXPECT_TRUE(predict_forward(ctx, root, o, "DA"));
}

TEST(Predict, LandingNeedsTheLandingReserve) {
  Case c;
  c.state.soc_fraction = 0.22;
  auto root = root_node(c.problem());
  Outcome o;
  o.emergency = true;
  Action land;
  land.kind = ActionKind::land;
  o.actions.push_back(land);
  auto ctx = c.ctx();
  auto p = predict_forward(ctx, root, o, "LI");
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().check, "landing_reserve");
}

// --- the case study ---------------------------------------------------------------------------

TEST(CaseStudy, WithTheAltitudeAmbiguityThePlanStartsWithTheAltitudeCheck) {
  Case c;
  c.ambiguity();
  for (auto mode : {SearchMode::first, SearchMode::best}) {
    c.options.mode = mode;
    auto d = c.decide();
    ASSERT_FALSE(d.plan.schemas.empty());
    EXPECT_EQ(d.plan.schemas.front(), "AD");
    ASSERT_FALSE(d.plan.steps.empty());
    EXPECT_EQ(d.plan.steps.front().kind, StepKind::maneuver);
    EXPECT_EQ(d.plan.steps.front().label, "altitude_check");
    // Planned for the worst outcome (LIDAR): then a divert to the third pad.
    EXPECT_EQ(d.plan.terminal, Terminal::divert);
    EXPECT_EQ(d.plan.site, "third");
  }
}

// The closed loop's case: the ambiguity appears mid-leg, away from any ad_allowed spot, at the
// survey's 4 m AGL, below the 9.144 m floor of the worst case (LIDAR). The AD schema flies on to
// the next ad_allowed waypoint as a transit raised above that floor (not as a survey leg, whose
// precision altitude may be lost), flies the maneuver there, and plans the rest for the worst.
TEST(CaseStudy, AmbiguityMidLegFliesToTheNextAllowedSpotAboveTheWorstCaseFloor) {
  Case c;
  c.ambiguity();
  c.state.position = {100, 0, 4};
  c.state.tags_here.clear();
  auto d = c.decide();
  ASSERT_FALSE(d.plan.schemas.empty());
  EXPECT_EQ(d.plan.schemas.front(), "AD");
  const auto maneuver = std::find_if(d.plan.steps.begin(), d.plan.steps.end(),
                                     [](const Step& s) { return s.kind == StepKind::maneuver; });
  ASSERT_NE(maneuver, d.plan.steps.end());
  EXPECT_EQ(maneuver->label, "altitude_check");
  ASSERT_NE(maneuver, d.plan.steps.begin());
  for (auto s = d.plan.steps.begin(); s != maneuver; ++s) {
    EXPECT_EQ(s->kind, StepKind::go_to);
    EXPECT_FALSE(s->survey) << s->label;
    EXPECT_GE(s->alt_agl_m, 9.144) << s->label;
  }
  // The maneuver is flown at the first ad_allowed waypoint ahead (w3; w2 is not allowed).
  EXPECT_EQ(std::prev(maneuver)->label, "w3");
  EXPECT_EQ(d.plan.terminal, Terminal::divert);
}

// An impact that forces a mode (the S1000's GPS loss of fix → land) ends planned flight: FP, S
// and DA say why they do not apply, and the plan is to land where the aircraft is.
TEST(CaseStudy, AForcedLandingModeLeavesOnlyLandingNow) {
  Case c;
  fml::Impact gps_lost;
  gps_lost.faults = {Ids::gps};
  gps_lost.force_mode = c.model.mode_index("land");
  ASSERT_NE(*gps_lost.force_mode, fml::kNone);
  c.model.impacts.push_back(gps_lost);
  c.health.labels[Ids::gps] = FaultLabel::bad;
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::land_now);
  for (const char* schema : {"FP", "DA"}) {
    const auto nodes = nodes_of(d.trace, schema);
    ASSERT_FALSE(nodes.empty()) << schema;
    ASSERT_TRUE(nodes.front()->rejection) << schema;
    EXPECT_EQ(nodes.front()->rejection->check, "forced_mode") << schema;
  }
}

TEST(CaseStudy, WithLidarBadTheDmDivertsToTheThirdPadForTheRightReasons) {
  Case c;
  c.lidar_bad();
  auto d = c.decide();
  EXPECT_EQ(d.status, SearchStatus::found);
  EXPECT_EQ(d.plan.terminal, Terminal::divert);
  EXPECT_EQ(d.plan.site, "third");
  EXPECT_EQ(d.plan.schemas, std::vector<std::string>{"DA"});
  EXPECT_EQ(d.plan.severity, 2);
  auto fp = nodes_of(d.trace, "FP");
  ASSERT_EQ(fp.size(), 1u);
  EXPECT_EQ(fp[0]->verdict, Verdict::not_applicable);
  EXPECT_EQ(fp[0]->rejection->check, "requires_function");
  auto r = nodes_of(d.trace, "R");
  ASSERT_FALSE(r.empty());
  EXPECT_NE(r[0]->verdict, Verdict::accepted);
  auto s = nodes_of(d.trace, "S");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0]->rejection->check, "profile");
  auto south = node_with(d.trace, "DA", "site", "south");
  ASSERT_NE(south, nullptr);
  EXPECT_EQ(south->verdict, Verdict::rejected);
  EXPECT_EQ(south->rejection->check, "fence");
  EXPECT_NE(south->rejection->detail.find("precision_altitude"), std::string::npos);
  auto nw = node_with(d.trace, "DA", "site", "northwest");
  ASSERT_NE(nw, nullptr);
  EXPECT_EQ(nw->verdict, Verdict::rejected);
  EXPECT_EQ(nw->rejection->check, "reserved_volume");
  auto third = node_with(d.trace, "DA", "site", "third");
  ASSERT_NE(third, nullptr);
  EXPECT_EQ(third->verdict, Verdict::chosen);
  EXPECT_FALSE(third->route.empty());
  EXPECT_TRUE(nodes_of(d.trace, "LI").empty());  // never needed
}

TEST(CaseStudy, NoFenceSendsItToTheSouthPad) {
  Case c;
  c.lidar_bad();
  c.air.fences.clear();
  EXPECT_EQ(c.decide().plan.site, "south");
}

TEST(CaseStudy, NoOtherAircraftSendsItToTheNorthWestPadWhenShorter) {
  Case c;
  c.lidar_bad();
  c.air.foreign.clear();
  auto d = c.decide();
  EXPECT_EQ(d.plan.site, "northwest");
}

TEST(CaseStudy, ASecondLidarReconfiguresAndTheSurveyGoesOn) {
  Case c;
  c.model = testing::s1000_model(true);
  c.health.labels.assign(c.model.faults.size(), FaultLabel::good);
  c.lidar_bad();
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::mission_complete);
  ASSERT_GE(d.plan.schemas.size(), 2u);
  EXPECT_EQ(d.plan.schemas[0], "R");
  EXPECT_EQ(d.plan.schemas[1], "FP");
}

TEST(CaseStudy, TooLittleBatteryLandsImmediately) {
  Case c;
  c.lidar_bad();
  c.state.soc_fraction = 0.33;
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::land_now);
  EXPECT_EQ(d.plan.schemas, std::vector<std::string>{"LI"});
}

TEST(CaseStudy, NowhereSafeMeansParachute) {
  Case c;
  c.lidar_bad();
  c.state.soc_fraction = 0.05;
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::parachute);
  EXPECT_EQ(d.status, SearchStatus::infeasible);
}

TEST(CaseStudy, HealthyAircraftFinishesTheSurvey) {
  Case c;
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::mission_complete);
  EXPECT_EQ(d.plan.schemas.size(), c.mission.waypoints.size() + 1);
  EXPECT_EQ(d.plan.severity, 0);
}

// --- search contract ----------------------------------------------------------------------------

TEST(Search, ANodeBudgetOfOneStillAnswersWithTheFallback) {
  Case c;
  c.lidar_bad();
  c.options.budget.max_nodes = 1;
  auto d = c.decide();
  EXPECT_EQ(d.status, SearchStatus::timeout);
  EXPECT_TRUE(d.plan.terminal == Terminal::land_now || d.plan.terminal == Terminal::parachute);
}

TEST(Search, TheDeadlineIsTheCallersClock) {
  Case c;
  c.lidar_bad();
  double fake_now = 0;
  c.options.budget.now_s = [&] { return fake_now += 1; };  // every look costs a second
  c.options.budget.deadline_s = 3;
  auto d = c.decide();
  EXPECT_EQ(d.status, SearchStatus::timeout);
  EXPECT_LE(d.trace.expanded, 3u);
}

// A capped trace is the first nodes of the full one, verdicts, reasons and routes included, and
// says it was cut; the plan does not depend on the cap (only the first `trace_cap` nodes are
// stored, whatever the search explores).
TEST(Search, ACappedTraceIsThePrefixOfTheFullTrace) {
  for (const bool ambiguity : {false, true})
    for (const SearchMode mode : {SearchMode::first, SearchMode::best}) {
      Case c;
      if (ambiguity)
        c.ambiguity();
      else
        c.lidar_bad();
      c.options.mode = mode;
      c.options.trace_cap = 100000;
      const auto full = c.decide();
      ASSERT_FALSE(full.trace.truncated);
      ASSERT_GE(full.trace.nodes.size(), 6u);
      // Every node got its verdict: a refusal with its reason, or an acceptance without one.
      for (const auto& n : full.trace.nodes) {
        const bool refused = n.verdict == Verdict::rejected ||
                             n.verdict == Verdict::not_applicable || n.verdict == Verdict::pruned;
        EXPECT_EQ(refused, n.rejection.has_value()) << "node " << n.id << " " << n.schema;
      }
      for (const std::size_t cap :
           {std::size_t{1}, std::size_t{2}, std::size_t{5}, full.trace.nodes.size() - 1}) {
        c.options.trace_cap = cap;
        const auto part = c.decide();
        ASSERT_EQ(part.trace.nodes.size(), cap);
        EXPECT_TRUE(part.trace.truncated);
        EXPECT_EQ(part.plan.schemas, full.plan.schemas);
        EXPECT_EQ(part.plan.route, full.plan.route);
        for (std::size_t i = 0; i < cap; ++i) {
          const auto& a = part.trace.nodes[i];
          const auto& b = full.trace.nodes[i];
          EXPECT_EQ(a.id, i);
          EXPECT_EQ(a.id, b.id);
          EXPECT_EQ(a.parent, b.parent);
          EXPECT_EQ(a.schema, b.schema);
          EXPECT_EQ(a.args, b.args);
          EXPECT_EQ(a.verdict, b.verdict) << "node " << i << " cap " << cap;
          EXPECT_EQ(a.rejection.has_value(), b.rejection.has_value());
          if (a.rejection && b.rejection) {
            EXPECT_EQ(a.rejection->detail, b.rejection->detail);
          }
          EXPECT_EQ(a.route, b.route);
        }
      }
    }
}

TEST(Search, ValidatorRejectionsAreNeverEmitted) {
  Case c;
  c.lidar_bad();
  c.options.checker = [](const Plan& p) {
    std::vector<Rejection> v;
    if (p.site == "third") v.push_back({"test", "refused by the test checker", {}, 0});
    return v;
  };
  auto d = c.decide();
  EXPECT_NE(d.plan.site, "third");
  EXPECT_GE(d.validator_rejections, 1u);
  EXPECT_TRUE(d.plan.validated);
}

TEST(Search, BestModePrefersTheLargerMarginAmongEqualPlans) {
  Case c;
  c.lidar_bad();
  c.air.fences.clear();
  c.air.foreign.clear();
  c.options.mode = SearchMode::best;
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::divert);
  EXPECT_EQ(d.plan.site, "south");  // nearest: the most charge left
}

TEST(Search, StartInsideAReservedVolumeLeavesIt) {
  Case c;
  c.lidar_bad();
  c.air.foreign.push_back({"popup", -20, 20, -20, 20, 0, 50});
  auto d = c.decide();
  EXPECT_NE(d.plan.terminal, Terminal::parachute);
  EXPECT_EQ(d.plan.site, "third");
}

TEST(Search, EmptyMissionIsConcluded) {
  Case c;
  c.mission.waypoints.clear();
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::mission_complete);
  EXPECT_TRUE(d.plan.steps.empty());
}

TEST(Search, NonFiniteStateIsNeverACrash) {
  Case c;
  c.state.position.east_m = std::numeric_limits<double>::quiet_NaN();
  c.state.soc_fraction = std::numeric_limits<double>::infinity();
  auto d = c.decide();
  EXPECT_EQ(d.plan.terminal, Terminal::parachute);
}

// --- brute-force references on small random worlds ------------------------------------------

// Every complete plan, in the depth-first order of the schemas, without bounds or cuts.
void enumerate(const Problem& pr, const Context& ctx, const SchemaSet& set, const Node& node,
               int root_diagnoses, std::vector<Step>& steps, std::vector<std::string>& used,
               std::vector<Plan>& out) {
  if (static_cast<std::size_t>(node.depth) >= pr.mission.waypoints.size() + 8) return;
  for (const auto& s : set.schemas()) {
    if (s->root_only() && !node.root) continue;
    s->expand(ctx, node, [&](Candidate&& c) {
      if (c.not_applicable) return false;
      auto p = predict_forward(ctx, node, c.outcome, s->name());
      if (!p) return false;
      const std::size_t mark = steps.size();
      steps.insert(steps.end(), p->steps.begin(), p->steps.end());
      used.emplace_back(s->name());
      if (c.outcome.terminal) {
        Plan plan;
        plan.terminal = *c.outcome.terminal;
        plan.severity = p->node.severity;
        plan.goals_lost = p->node.goals_lost;
        int flown = 0;
        for (const auto& [id, n] : p->node.state.procedures_flown) flown += static_cast<int>(n);
        plan.diagnoses = flown - root_diagnoses;
        plan.energy_margin = p->node.battery.soc_pessimistic - pr.limits.soc_landing_reserve;
        plan.duration_s = p->node.state.t_s - pr.state.t_s;
        plan.schemas = used;
        plan.steps = steps;
        plan.site = c.outcome.site;
        out.push_back(std::move(plan));
      } else {
        p->node.caps = get_ac_capabilities(pr.model, p->node.state, p->node.health);
        enumerate(pr, ctx, set, p->node, root_diagnoses, steps, used, out);
      }
      steps.resize(mark);
      used.pop_back();
      return false;
    });
  }
}

Case random_case() {
  Case c;
  c.mission.allow_shortcuts = *rc::gen::arbitrary<bool>();
  for (auto& w : c.mission.waypoints) w.no_skip = *rc::gen::inRange(0, 4) == 0;
  c.mission.waypoints.resize(*rc::gen::inRange<std::size_t>(0, 5));
  c.air.foreign.clear();
  const int n = *rc::gen::inRange(0, 4);
  for (int i = 0; i < n; ++i) {
    const double x = *rc::gen::inRange(-300, 400), y = *rc::gen::inRange(-200, 300);
    const double t0 = *rc::gen::inRange(900, 1300);
    c.air.foreign.push_back({"r" + std::to_string(i), x, x + *rc::gen::inRange(10, 150), y,
                             y + *rc::gen::inRange(10, 150), 0, 120, t0,
                             t0 + *rc::gen::inRange(10, 400)});
  }
  if (*rc::gen::arbitrary<bool>()) c.air.fences.clear();
  c.state.soc_fraction = *rc::gen::inRange(20, 90) / 100.0;
  switch (*rc::gen::inRange(0, 4)) {
    case 0: c.lidar_bad(); break;
    case 1: c.ambiguity(); break;
    case 2: c.health.labels[Ids::battery] = FaultLabel::bad; break;
    default: break;
  }
  if (*rc::gen::arbitrary<bool>()) c.model = testing::s1000_model(true);
  c.health.labels.resize(c.model.faults.size(), FaultLabel::good);
  return c;
}

std::vector<Plan> all_plans(const Case& c) {
  std::vector<Plan> out;
  std::vector<Step> steps;
  std::vector<std::string> used;
  auto pr = c.problem();
  auto ctx = c.ctx();
  const auto set = table1_schemas();
  auto root = root_node(pr);
  int flown = 0;
  for (const auto& [id, n] : root.state.procedures_flown) flown += static_cast<int>(n);
  enumerate(pr, ctx, set, root, flown, steps, used, out);
  return out;
}

RC_GTEST_PROP(SearchProperty, BestEqualsTheOptimumOfAnExhaustiveEnumeration, ()) {
  Case c = random_case();
  const auto plans = all_plans(c);
  RC_ASSERT(!plans.empty());  // P is always there
  const Plan* opt = &plans.front();
  for (const auto& p : plans)
    if (better(p, *opt)) opt = &p;
  c.options.mode = SearchMode::best;
  // With a trace (every candidate judged) and without (the hopeless ones skipped).
  for (const std::size_t trace_cap : {std::size_t{20000}, std::size_t{0}}) {
    c.options.trace_cap = trace_cap;
    const auto d = c.decide();
    RC_ASSERT(d.status != SearchStatus::best_so_far);
    // Same place in the plan order (neither is better than the other).
    RC_ASSERT(!better(d.plan, *opt));
    RC_ASSERT(!better(*opt, d.plan));
    RC_ASSERT(d.plan.terminal == opt->terminal);
    RC_ASSERT(d.plan.severity == opt->severity);
  }
}

// Without a trace, best mode skips the candidates that cannot beat the best plan so far (the
// bound of Search::hopeless); the plan must be the very plan the traced search finds.
RC_GTEST_PROP(SearchProperty, BestWithoutATraceSkipsOnlyWhatCannotWin, ()) {
  Case c = random_case();
  c.options.mode = SearchMode::best;
  const auto traced = c.decide();
  c.options.trace_cap = 0;
  const auto lean = c.decide();
  RC_ASSERT(lean.status == traced.status);
  RC_ASSERT(testing::same_plan(lean.plan, traced.plan));
  RC_ASSERT(lean.trace.expanded <= traced.trace.expanded);
}

// Without a trace, best mode validates an incumbent only when something depends on it (a bound,
// a plan that does not beat it, the end): one that a better plan replaces is never checked.
// With a checker that refuses some plans (a function of the plan alone), the plan must still be
// the traced search's, with no more checks and no more refusals.
RC_GTEST_PROP(SearchProperty, BestWithoutATraceChecksOnlyTheIncumbentsThatMatter, ()) {
  Case c = random_case();
  c.options.mode = SearchMode::best;
  const std::size_t salt = *rc::gen::inRange<std::size_t>(0, 3);
  const std::size_t every = *rc::gen::inRange<std::size_t>(1, 4);  // 1: refuses everything
  std::size_t calls = 0;
  c.options.checker = [&](const Plan& p) {
    ++calls;
    std::vector<Rejection> v;
    const std::size_t h = std::hash<std::string>{}(p.site + "/" + p.route) + p.steps.size() + salt;
    if (h % every == 0) v.push_back({"test", "refused by the test checker", {}, 0});
    return v;
  };
  const auto traced = c.decide();
  const std::size_t traced_calls = calls;
  calls = 0;
  c.options.trace_cap = 0;
  const auto lean = c.decide();
  RC_ASSERT(lean.status == traced.status);
  RC_ASSERT(testing::same_plan(lean.plan, traced.plan));
  RC_ASSERT(lean.plan.validated == traced.plan.validated);
  RC_ASSERT(lean.trace.expanded <= traced.trace.expanded);
  RC_ASSERT(calls <= traced_calls);
  RC_CLASSIFY(calls < traced_calls, "fewer checks");
  RC_ASSERT(lean.validator_rejections <= traced.validator_rejections);
}

RC_GTEST_PROP(SearchProperty, FirstEqualsTheFirstPlanOfThePapersOrder, ()) {
  Case c = random_case();
  const auto plans = all_plans(c);
  RC_ASSERT(!plans.empty());
  const auto d = c.decide();
  RC_ASSERT(d.plan.schemas == plans.front().schemas);
  RC_ASSERT(d.plan.terminal == plans.front().terminal);
  RC_ASSERT(d.plan.site == plans.front().site);
}

RC_GTEST_PROP(SearchProperty, AnswersWithinTheNodeBudgetAlways, ()) {
  Case c = random_case();
  c.options.budget.max_nodes = *rc::gen::inRange<std::size_t>(0, 30);
  c.options.mode = *rc::gen::arbitrary<bool>() ? SearchMode::best : SearchMode::first;
  const auto d = c.decide();
  RC_ASSERT(d.trace.expanded <= c.options.budget.max_nodes);
  RC_ASSERT(!d.plan.schemas.empty() || d.plan.terminal == Terminal::mission_complete);
}

// Over flat terrain the ceiling check finds the highest of its samples without scanning them:
// it must be what the scan of every sample finds — the definition, written out here (samples
// every 10 m, the first that reaches the highest) — for legs that climb, descend or stay level,
// down to climbs so small that the last samples round to the same height.
RC_GTEST_PROP(WorldAirspaceProperty, TheHighestSampleOverFlatTerrainIsTheScansOne, ()) {
  world::WorldData d;
  const double ground = *rc::gen::inRange(-50, 500);
  d.terrain.flat_elevation_amsl_m = ground;
  auto w = world::World::build(std::move(d));
  RC_ASSERT(w.has_value());
  const WorldAirspace air(*w);
  auto coordinate = [] { return *rc::gen::inRange(-200000, 200000) / 100.0; };
  Leg leg;
  leg.from = {coordinate(), coordinate(), ground + *rc::gen::inRange(0, 12000) / 100.0};
  leg.to = {coordinate(), coordinate(), leg.from.alt_amsl_m};
  switch (*rc::gen::inRange(0, 4)) {
    case 0: leg.to.alt_amsl_m += *rc::gen::inRange(1, 5000) / 100.0; break;  // climbs
    case 1: leg.to.alt_amsl_m -= *rc::gen::inRange(1, 5000) / 100.0; break;  // descends
    case 2: leg.to.alt_amsl_m += *rc::gen::inRange(1, 1000) * 1e-14; break;  // barely climbs
    default: break;                                                          // level
  }
  leg.t0_s = 0;
  leg.t1_s = 10;
  const auto profile = air.terrain_along(leg);
  const double len = std::hypot(leg.to.east_m - leg.from.east_m, leg.to.north_m - leg.from.north_m);
  const int n = std::clamp(static_cast<int>(len / 10.0), 1, 1000);
  double highest = -std::numeric_limits<double>::infinity();
  Position at;
  for (int i = 0; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    const Position q{leg.from.east_m + (leg.to.east_m - leg.from.east_m) * s,
                     leg.from.north_m + (leg.to.north_m - leg.from.north_m) * s,
                     leg.from.alt_amsl_m + (leg.to.alt_amsl_m - leg.from.alt_amsl_m) * s};
    if (q.alt_amsl_m - ground > highest) {
      highest = q.alt_amsl_m - ground;
      at = q;
    }
  }
  RC_ASSERT(profile.max_agl_m == highest);
  RC_ASSERT(profile.max_at == at);
}

}  // namespace
}  // namespace haven::planning
