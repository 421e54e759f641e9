#include "haven/prognostics/aircraft.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/core/file.hpp"
#include "haven/prognostics/profile.hpp"

namespace haven::prognostics {
namespace {

using ::testing::HasSubstr;

std::string example(const std::string& relative) {
  auto text = core::read_text_file(std::string(HAVEN_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(text.has_value());
  return text.value_or("");
}

TEST(Aircraft, TheS1000ExampleIsASixCellPackHoveringAtAbout1500W) {
  auto aircraft = parse_aircraft(example("examples/s1000/aircraft.yaml"), "aircraft.yaml");
  ASSERT_TRUE(aircraft) << aircraft.error().details.format_all();
  EXPECT_EQ(aircraft->name, "S1000+");
  EXPECT_EQ(aircraft->battery.form, BatteryForm::cell_pack);
  EXPECT_EQ(aircraft->cell_count_series, 6);
  const Predictor predictor = aircraft->predictor();
  EXPECT_NEAR(predictor.power_model().hover_power_w(), 1500.0, 30.0);
  const auto current = predictor.battery().current_a(0.8, predictor.power_model().hover_power_w());
  ASSERT_TRUE(current);
  EXPECT_NEAR(*current, 68.0, 6.0);  // prognostics.md: "6S pack ~ 68 A in hover"
  EXPECT_DOUBLE_EQ(aircraft->nominal_limits().min_voltage_v, 6 * 3.5);
  EXPECT_DOUBLE_EQ(aircraft->pessimistic_limits().min_voltage_v, 6 * 3.3);
  EXPECT_DOUBLE_EQ(aircraft->uncertainty.worst_wind_mps, 8.0);
}

TEST(Aircraft, AParametricPackIsRead) {
  const std::string text = R"(name: small
mass_kg: 1.5
rotors: {count: 4, radius_m: 0.127}
efficiency: {hover: 0.5, climb: 0.5}
speeds: {cruise_mps: 5, max_mps: 10, max_climb_mps: 2, max_descent_mps: 1}
battery: {form: parametric, series: 3, energy_j: 202426.858, v_l_v: 11.148, lambda: 0.046,
          gamma: 3.355, mu_v: 2.759, beta: 8.482, resistance_ohm: 0.027}
)";
  auto aircraft = parse_aircraft(text, "small.yaml");
  ASSERT_TRUE(aircraft) << aircraft.error().details.format_all();
  EXPECT_EQ(aircraft->battery.form, BatteryForm::parametric);
  EXPECT_DOUBLE_EQ(aircraft->battery.parametric.energy_j, 202426.858);
  EXPECT_DOUBLE_EQ(aircraft->nominal_limits().min_voltage_v, 3 * 3.5);
}

TEST(Aircraft, EveryProblemIsReportedWithItsLineAndColumn) {
  const std::string text = R"(name: bad
mass_kg: -3
rotors: {count: 8, radus_m: 0.19}
efficiency: {hover: 1.5, climb: 0.5}
speeds: {cruise_mps: 5, max_mps: 10, max_climb_mps: 2, max_descent_mps: nan}
battery:
  form: cell_pack
  series: 6
  parallel: 2
  cell_capacity_ah: 10
  cell_resistance_ohm: 0.003
  cell_ocv: [[0, 3.3], [0.5, 3.8], [1, 4.2]]
)";
  auto aircraft = parse_aircraft(text, "bad.yaml");
  ASSERT_FALSE(aircraft);
  EXPECT_EQ(core::exit_code(aircraft.error().kind), 2);
  const std::string all = aircraft.error().details.format_all();
  EXPECT_THAT(all,
              HasSubstr("bad.yaml:2:10: error: aircraft.mass_kg must be in (0, 100000], got -3"));
  EXPECT_THAT(all, HasSubstr("bad.yaml:3:20: error: rotors: unknown key 'radus_m'"));
  EXPECT_THAT(all, HasSubstr("did you mean 'radius_m'?"));
  EXPECT_THAT(all, HasSubstr("rotors: missing key 'radius_m'"));
  EXPECT_THAT(all, HasSubstr("bad.yaml:4:21: error: efficiency.hover must be in (0, 1]"));
  EXPECT_THAT(all, HasSubstr("speeds.max_descent_mps must be a finite number"));
  EXPECT_THAT(all,
              HasSubstr("bad.yaml:12:13: error: battery.cell_ocv needs at least 11 points, got 3"));
}

TEST(Aircraft, YamlSyntaxErrorsAreLocated) {
  auto aircraft = parse_aircraft("name: [unclosed\n", "broken.yaml");
  ASSERT_FALSE(aircraft);
  EXPECT_THAT(aircraft.error().details.format_all(),
              HasSubstr("broken.yaml:2:1: error: YAML syntax"));
}

TEST(Aircraft, AMissingFileIsUnreadable) {
  auto aircraft = load_aircraft("/nonexistent/aircraft.yaml");
  ASSERT_FALSE(aircraft);
  EXPECT_EQ(aircraft.error().kind, core::ErrorKind::unreadable);
}

TEST(Aircraft, OcvTablesMustRiseAndSpanTheWholeCharge) {
  std::string ocv;
  for (int i = 0; i <= 10; ++i)
    ocv += "[" + std::to_string(i / 10.0) + ", " + (i == 5 ? "3.0" : "3.8") + "], ";
  const std::string text =
      "name: x\nmass_kg: 1\nrotors: {count: 4, radius_m: 0.1}\n"
      "efficiency: {hover: 0.5, climb: 0.5}\n"
      "speeds: {cruise_mps: 5, max_mps: 10, max_climb_mps: 2, max_descent_mps: 1}\n"
      "battery: {form: cell_pack, series: 1, parallel: 1, cell_capacity_ah: 1,\n"
      "  cell_resistance_ohm: 0, cell_ocv: [" +
      ocv + "]}\n";
  auto aircraft = parse_aircraft(text, "ocv.yaml");
  ASSERT_FALSE(aircraft);
  EXPECT_THAT(aircraft.error().details.format_all(), HasSubstr("voltage must not decrease"));
}

// --- energy profiles -------------------------------------------------------------------------
TEST(Profile, PowerRowsBecomeSegmentsUntilTheNextRow) {
  auto profile = parse_profile("# comment\nt_s,power_w\n0,1500\n10,1600\n\n25.5,0\n", "p.csv");
  ASSERT_TRUE(profile) << profile.error().details.format_all();
  EXPECT_EQ(profile->form, ProfileForm::power);
  ASSERT_EQ(profile->segments.size(), 2u);
  EXPECT_DOUBLE_EQ(profile->segments[0].duration_s, 10.0);
  EXPECT_DOUBLE_EQ(profile->segments[0].power_w, 1500.0);
  EXPECT_DOUBLE_EQ(profile->segments[1].duration_s, 15.5);
  EXPECT_DOUBLE_EQ(profile->segments[1].power_w, 1600.0);
}

TEST(Profile, KinematicRowsCarrySpeedClimbAndHeadwind) {
  auto profile =
      parse_profile("t_s,speed_mps,climb_mps,wind_mps\r\n0,5,1,2\r\n60,0,0,0\r\n", "k.csv");
  ASSERT_TRUE(profile) << profile.error().details.format_all();
  EXPECT_EQ(profile->form, ProfileForm::kinematic);
  ASSERT_EQ(profile->segments.size(), 1u);
  EXPECT_DOUBLE_EQ(profile->segments[0].ground_speed_mps, 5.0);
  EXPECT_DOUBLE_EQ(profile->segments[0].climb_mps, 1.0);
  EXPECT_DOUBLE_EQ(profile->segments[0].headwind_mps, 2.0);
  EXPECT_FALSE(std::isfinite(profile->segments[0].power_w));
}

TEST(Profile, BadCellsAreAllReportedWithLineAndColumn) {
  auto profile = parse_profile("t_s,power_w\n0,abc\n5,-1\n3,100\n9\n", "bad.csv");
  ASSERT_FALSE(profile);
  const std::string all = profile.error().details.format_all();
  EXPECT_THAT(all, HasSubstr("bad.csv:2:3: error: power_w: expected a finite number, got 'abc'"));
  EXPECT_THAT(all, HasSubstr("bad.csv:3:3: error: power_w must be >= 0"));
  EXPECT_THAT(all, HasSubstr("bad.csv:5:1: error: expected 2 values"));
}

TEST(Profile, TimeMustIncreaseAndTheHeaderMustBeKnown) {
  auto a = parse_profile("t_s,power_w\n0,1\n0,2\n", "t.csv");
  ASSERT_FALSE(a);
  EXPECT_THAT(a.error().details.format_all(), HasSubstr("t.csv:3:1: error: t_s must increase"));
  auto b = parse_profile("time,watts\n0,1\n", "h.csv");
  ASSERT_FALSE(b);
  EXPECT_THAT(b.error().details.format_all(), HasSubstr("h.csv:1:1: error: expected a header"));
  EXPECT_FALSE(parse_profile("", "e.csv"));
  EXPECT_FALSE(parse_profile("t_s,power_w\n0,5\n", "one.csv"));
}

TEST(Profile, TheExampleProfilesRead) {
  for (const char* name : {"examples/s1000/profiles/survey_power.csv",
                           "examples/s1000/profiles/survey_kinematic.csv"}) {
    auto profile = parse_profile(example(name), name);
    ASSERT_TRUE(profile) << profile.error().details.format_all();
    EXPECT_FALSE(profile->segments.empty());
  }
}

}  // namespace
}  // namespace haven::prognostics
