// Malformed FML: every case names the message it must produce and, with a "@@" marker in the
// text, the exact place (line and column) the message must point at.
#include <map>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "haven/fml/load.hpp"

namespace haven::fml {
namespace {

using ::testing::HasSubstr;

struct Marked {
  std::string text;
  std::uint32_t line = 0;
  std::uint32_t column = 0;
};

// Removes the "@@" marker and returns the 1-based line and column where it stood.
Marked unmark(const std::string& s) {
  Marked m;
  const auto at = s.find("@@");
  m.text = s;
  if (at == std::string::npos) return m;
  m.text.erase(at, 2);
  m.line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < at; ++i)
    if (s[i] == '\n') {
      ++m.line;
      line_start = i + 1;
    }
  m.column = static_cast<std::uint32_t>(at - line_start + 1);
  return m;
}

using Files = std::map<std::string, std::string>;

IncludeReader memory_reader(const Files& files) {
  return [files](const std::filesystem::path& p) -> core::Result<std::string> {
    auto it = files.find(p.lexically_normal().string());
    if (it == files.end()) return core::fail(core::ErrorKind::unreadable, "no such file");
    return it->second;
  };
}

core::Error load_error(const std::string& text, const Files& files = {},
                       const std::string& name = "m.fml.yaml") {
  auto r = load_model_text(text, name, nullptr, memory_reader(files));
  EXPECT_FALSE(r.has_value()) << "expected the model to be rejected:\n" << text;
  if (r) return {};
  return r.error();
}

const std::string kHead = "fml: 1\nsystem: s\nmodes: [a, b]\n";

struct Case {
  const char* name;
  std::string text;  // with a "@@" marker where the diagnostic must point
  const char* message;
  const char* hint = "";
  core::ErrorKind kind = core::ErrorKind::invalid;
  const char* file = "m.fml.yaml";
};

std::vector<Case> cases() {
  const std::string comp = kHead + "components:\n  - id: c\n";
  return {
      {"syntax_unclosed_flow", "fml: 1\nsystem: s\nmodes: [a, b\n@@", "YAML syntax error", "",
       core::ErrorKind::parse},
      {"syntax_bad_indent", "fml: 1\nsystem: s\n  modes@@: [a]\n", "YAML syntax error", "",
       core::ErrorKind::parse},
      {"top_not_a_map", "@@- a\n- b\n", "expected a map of FML keys"},
      {"unknown_top_key", kHead + "@@component: []\n", "unknown key 'component'",
       "did you mean 'components'?"},
      {"duplicate_key", kHead + "@@modes: [c]\n", "duplicate key 'modes'"},
      {"missing_system", "@@fml: 1\nmodes: [a]\n", "missing key 'system'"},
      {"unsupported_version", "fml: @@2\nsystem: s\nmodes: [a]\n", "unsupported FML version 2"},
      {"modes_not_a_list", "fml: 1\nsystem: s\nmodes: @@auto\n", "modes: expected a list",
       "write a list: [auto]"},
      {"bad_mode_name", "fml: 1\nsystem: s\nmodes: [a, @@Auto]\n", "'Auto' is not a valid name"},
      {"duplicate_mode", "fml: 1\nsystem: s\nmodes: [a, @@a]\n", "duplicate mode 'a'"},
      {"no_modes", "fml: 1\nsystem: s\nmodes: @@[]\n", "expected at least one mode"},
      {"variable_min_above_max", kHead + "variables:\n  @@alt_m: {unit: m, min: 5, max: 1}\n",
       "min 5 is above max 1"},
      {"variable_missing_unit", kHead + "variables:\n  @@alt_m: {min: 0}\n", "missing key 'unit'"},
      {"variable_not_a_map", kHead + "variables:\n  alt_m: @@3\n",
       "expected a map, found a scalar"},
      {"prior_out_of_range", comp + "    faults: [{id: f, prior: @@1.5}]\n",
       "expected a probability in [0, 1]"},
      {"prior_not_a_number", comp + "    faults: [{id: f, prior: @@high}]\n",
       "expected a number, found 'high'"},
      {"component_missing_id", kHead + "components:\n  - @@faults: [f]\n",
       "component: missing key 'id'"},
      {"component_unknown_key", comp + "    @@fualts: [f]\n", "unknown key 'fualts'",
       "did you mean 'faults'?"},
      {"unknown_cause", comp + "    faults: [stuck]\n    anomalies: [{id: a, causes: [@@stuk]}]\n",
       "unknown cause 'stuk'", "did you mean 'stuck'?"},
      {"duplicate_fault", comp + "    faults: [f, @@f]\n", "duplicate name 'f' in component 'c'"},
      {"duplicate_component", kHead + "components:\n  - {id: c}\n  - {id: @@c}\n",
       "duplicate component 'c'"},
      {"name_clash_component_fault", comp + "    faults: [@@x]\n    components:\n      - {id: x}\n",
       "duplicate name 'x' in component 'c': already used by a component"},
      {"delay_min_above_max",
       comp + "    faults: [f]\n    anomalies: [{id: a, causes: [f], delay_s: @@[3, 1]}]\n",
       "maximum delay 1 is below the minimum 3"},
      {"delay_negative",
       comp + "    faults: [f]\n    anomalies: [{id: a, causes: [f], delay_s: @@[-1, 1]}]\n",
       "minimum delay must be finite and ≥ 0"},
      {"delay_wrong_shape",
       comp + "    faults: [f]\n    anomalies: [{id: a, causes: [f], delay_s: @@[1, 2, 3]}]\n",
       "expected [min, max] seconds, found a list of 3"},
      {"gate_invalid",
       comp + "    faults: [f]\n    anomalies: [{id: a, causes: [f], gate: @@xor}]\n",
       "expected 'or' or 'and', found 'xor'"},
      {"effect_unknown_function",
       kHead + "functions: [{id: navigation}]\ncomponents:\n  - id: c\n    faults: [f]\n"
               "    effects: [{id: e, function: @@navigaton, causes: [f]}]\n",
       "unknown function 'navigaton'", "did you mean 'navigation'?"},
      {"effect_missing_function", comp + "    faults: [f]\n    effects: [@@{id: e, causes: [f]}]\n",
       "missing key 'function'"},
      {"cause_is_an_effect",
       kHead + "functions: [{id: g}]\ncomponents:\n  - id: c\n    faults: [f]\n"
               "    effects: [{id: e, function: g, causes: [f]}]\n"
               "    anomalies: [{id: a, causes: [@@e]}]\n",
       "'c.e' is an effect; effects are terminal"},
      {"cause_is_a_component",
       kHead + "components:\n  - id: c\n    faults: [f]\n    anomalies: [{id: a, causes: [@@c]}]\n",
       "'c' is a component; expected a fault, anomaly, test or port"},
      {"missing_causes", comp + "    faults: [f]\n    anomalies: [@@{id: a}]\n",
       "missing key 'causes'"},
      {"no_such_input_port",
       comp + "    ports: {in: [baro_alt]}\n    anomalies: [{id: a, causes: [@@in.baro_alt2]}]\n",
       "component 'c' has no input port 'baro_alt2'", "did you mean 'in.baro_alt'?"},
      {"connection_from_input_port",
       kHead + "components:\n  - {id: x, ports: {in: [p]}}\n  - {id: y, ports: {in: [q]}}\n"
               "connections:\n  - {from: @@x.p, to: y.q}\n",
       "'x.p' is an input port; a connection goes from an output port"},
      {"connection_to_output_port",
       kHead + "components:\n  - {id: x, ports: {out: [p]}}\n  - {id: y, ports: {out: [q]}}\n"
               "connections:\n  - {from: x.p, to: @@y.q}\n",
       "'y.q' is an output port; a connection goes to an input port"},
      {"connection_unknown_port",
       kHead + "components:\n  - {id: x, ports: {out: [alt]}}\n  - {id: y, ports: {in: [alt]}}\n"
               "connections:\n  - {from: @@x.al, to: y.alt}\n",
       "unknown port 'x.al'", "did you mean 'x.alt'?"},
      {"connection_missing_to",
       kHead + "components:\n  - {id: x, ports: {out: [p]}}\n"
               "connections:\n  - @@{from: x.p}\n",
       "missing key 'to'"},
      {"output_for_undeclared_port",
       comp +
           "    ports: {out: [alt]}\n    faults: [f]\n    outputs: [{port: @@alt2, causes: [f]}]\n",
       "component 'c' has no output port 'alt2'", "did you mean 'alt'?"},
      {"output_for_input_port",
       comp +
           "    ports: {in: [alt]}\n    faults: [f]\n    outputs: [{port: @@alt, causes: [f]}]\n",
       "'alt' is an input port; output rules drive output ports"},
      {"test_undeclared_mode",
       comp + "    faults: [f]\n    tests: [{id: t, causes: [f], modes: [a, @@flight]}]\n",
       "undeclared mode 'flight'"},
      {"edge_undeclared_mode",
       comp + "    faults: [f]\n    anomalies: [{id: x, causes: [{ref: f, modes: [@@bb]}]}]\n",
       "undeclared mode 'bb'", "did you mean 'b'?"},
      {"function_two_parents",
       kHead + "functions:\n  - {id: p, all: [x]}\n  - {id: q, all: [@@x]}\n  - {id: x}\n",
       "function 'x' has two parents, 'p' and 'q'"},
      {"function_self_child", kHead + "functions:\n  - {id: p, all: [@@p]}\n",
       "function 'p' lists itself as a sub-function"},
      {"function_all_and_any", kHead + "functions:\n  - {id: p, all: [x], @@any: [y]}\n",
       "give either 'all' or 'any', not both"},
      {"function_children_and_implementers",
       kHead + "components: [{id: c}]\nfunctions:\n  - {id: @@p, all: [x], implemented_by: [c]}\n"
               "  - {id: x}\n",
       "a function with sub-functions is not implemented directly"},
      {"function_unknown_child",
       kHead + "functions:\n  - {id: p, all: [@@mising]}\n  - {id: missing}\n",
       "unknown function 'mising'", "did you mean 'missing'?"},
      {"implemented_by_unknown_component",
       kHead + "components: [{id: lidar}]\nfunctions:\n  - {id: p, implemented_by: [@@lidr]}\n",
       "unknown component 'lidr'", "did you mean 'lidar'?"},
      {"duplicate_function", kHead + "functions:\n  - {id: p}\n  - {id: @@p}\n",
       "duplicate function 'p'"},
      {"impact_unknown_fault",
       kHead + "components: [{id: c, faults: [stuck]}]\nimpacts:\n  - faults: [@@c.stuk]\n",
       "unknown fault 'c.stuk'", "did you mean 'c.stuck'?"},
      {"impact_names_an_anomaly",
       kHead + "components: [{id: c, faults: [f], anomalies: [{id: a, causes: [f]}]}]\n"
               "impacts:\n  - faults: [@@c.a]\n",
       "'c.a' is an anomaly, expected a fault"},
      {"restrict_undeclared_variable",
       kHead + "variables: {alt_agl_m: {unit: m, min: 0, max: 120}}\n"
               "components: [{id: c, faults: [f]}]\n"
               "impacts:\n  - {faults: [c.f], restrict: {@@alt_agl: {min: 9}}}\n",
       "undeclared variable 'alt_agl'", "did you mean 'alt_agl_m'?"},
      {"restrict_outside_range",
       kHead + "variables: {alt_agl_m: {unit: m, min: 0, max: 120}}\n"
               "components: [{id: c, faults: [f]}]\n"
               "impacts:\n  - {faults: [c.f], restrict: {alt_agl_m: @@{min: 130}}}\n",
       "min 130 of 'alt_agl_m' is outside its declared range [0, 120]"},
      {"range_without_bounds",
       kHead + "variables: {alt_agl_m: {unit: m}}\ncomponents: [{id: c, faults: [f]}]\n"
               "impacts:\n  - {faults: [c.f], restrict: {alt_agl_m: @@{}}}\n",
       "expected 'min' and/or 'max'"},
      {"procedure_enables_passive_test",
       kHead + "components: [{id: c, faults: [f, g], tests: [{id: t, causes: [f]}]}]\n"
               "refinements:\n  - group: [c.f, c.g]\n    procedures:\n"
               "      - {id: p, enables: [@@c.t]}\n",
       "procedure 'p' enables 'c.t', which is not an active test", "mark it 'active: true'"},
      {"procedure_enables_unknown_test",
       kHead +
           "components: [{id: c, faults: [f, g], tests: [{id: t, causes: [f], active: true}]}]\n"
           "refinements:\n  - group: [c.f, c.g]\n    procedures:\n"
           "      - {id: p, enables: [@@c.tt]}\n",
       "procedure 'p' enables unknown test 'c.tt'", "did you mean 'c.t'?"},
      {"procedure_undeclared_mode",
       kHead +
           "components: [{id: c, faults: [f, g], tests: [{id: t, causes: [f], active: true}]}]\n"
           "refinements:\n  - group: [c.f, c.g]\n    procedures:\n"
           "      - {id: p, enables: [c.t], requires: {mode: [@@auto]}}\n",
       "undeclared mode 'auto'"},
      {"procedure_negative_cost",
       kHead +
           "components: [{id: c, faults: [f, g], tests: [{id: t, causes: [f], active: true}]}]\n"
           "refinements:\n  - group: [c.f, c.g]\n    procedures:\n"
           "      - {id: p, enables: [c.t], cost: @@-1}\n",
       "procedure cost: expected ≥ 0, found -1"},
      {"procedure_fractional_max_uses",
       kHead +
           "components: [{id: c, faults: [f, g], tests: [{id: t, causes: [f], active: true}]}]\n"
           "refinements:\n  - group: [c.f, c.g]\n    procedures:\n"
           "      - {id: p, enables: [c.t], max_uses: @@1.5}\n",
       "max_uses: expected a whole number"},
      {"recovery_undeclared_result_mode",
       kHead + "components: [{id: c, faults: [f]}]\n"
               "recoveries:\n  - {id: r, trigger: [c.f], result_mode: @@cruise}\n",
       "undeclared mode 'cruise'"},
      {"recovery_missing_trigger", kHead + "recoveries:\n  - {id: @@r}\n", "missing key 'trigger'"},
      {"boolean_wrong",
       comp + "    faults: [f]\n    tests: [{id: t, causes: [f], active: @@maybe}]\n",
       "expected true or false, found 'maybe'"},
      {"not_a_reference", comp + "    faults: [f]\n    anomalies: [{id: a, causes: [@@f..g]}]\n",
       "'f..g' is not a valid reference"},
      {"include_missing", kHead + "include: [@@nothere.fml.yaml]\n",
       "cannot include 'nothere.fml.yaml'"},
  };
}

TEST(FmlMalformed, EachCaseGivesItsMessageAtItsPlace) {
  std::size_t checked = 0;
  for (const auto& c : cases()) {
    SCOPED_TRACE(c.name);
    const Marked m = unmark(c.text);
    ASSERT_NE(m.line, 0U) << "case without a marker";
    const core::Error e = load_error(m.text);
    EXPECT_EQ(e.kind, c.kind);
    bool found = false;
    for (const auto& d : e.details.items()) {
      if (d.severity != core::Severity::error) continue;
      if (d.message.find(c.message) == std::string::npos) continue;
      found = true;
      EXPECT_EQ(d.location.file, c.file);
      EXPECT_EQ(d.location.line, m.line) << d.message;
      EXPECT_EQ(d.location.column, m.column) << d.message;
      if (std::string(c.hint).empty()) continue;
      EXPECT_EQ(d.hint, c.hint) << d.message;
    }
    EXPECT_TRUE(found) << "no error '" << c.message << "' among:\n" << e.details.format_all();
    ++checked;
  }
  EXPECT_GE(checked, 30U);
}

TEST(FmlMalformed, FunctionCycleIsReported) {
  const auto e = load_error(kHead + "functions:\n  - {id: p, all: [q]}\n  - {id: q, all: [p]}\n");
  EXPECT_EQ(e.kind, core::ErrorKind::invalid);
  EXPECT_THAT(e.details.format_all(), HasSubstr("the function tree has a cycle: "));
  EXPECT_THAT(e.details.format_all(),
              HasSubstr("m.fml.yaml:5:10: error: the function tree has a cycle: p → q → p"));
}

TEST(FmlMalformed, ThreeFunctionCycleIsPrintedParentToChild) {
  const auto e = load_error(kHead +
                            "functions:\n  - {id: a, all: [b]}\n  - {id: b, all: [c]}\n"
                            "  - {id: c, all: [a]}\n");
  EXPECT_EQ(e.details.error_count(), 1U) << e.details.format_all();
  EXPECT_THAT(e.details.format_all(), HasSubstr("cycle: a → b → c → a"));
}

TEST(FmlMalformed, EveryProblemOfAFileInOneRun) {
  const std::string text = kHead +
                           "components:\n"
                           "  - id: c\n"
                           "    faults: [{id: f, prior: 2}]\n"                 // 1: prior
                           "    anomalies: [{id: a, causes: [g]}]\n"           // 2: unknown cause
                           "    tests: [{id: t, causes: [a], modes: [zz]}]\n"  // 3: mode
                           "functions: [{id: p, all: [q]}]\n";                 // 4: child
  const auto e = load_error(text);
  // The loader's problem (prior) stops before compilation, so the run reports the structural
  // errors of every file first; the same file without it shows the semantic ones together.
  EXPECT_EQ(e.details.error_count(), 1U) << e.details.format_all();
  std::string fixed = text;
  fixed.replace(fixed.find("prior: 2"), 8, "prior: 0.1");
  const auto e2 = load_error(fixed);
  EXPECT_EQ(e2.details.error_count(), 3U) << e2.details.format_all();
}

TEST(FmlMalformed, StructuralProblemsOfAllFilesTogether) {
  Files files = {{"sub.fml.yaml", "components:\n  - {id: d, fualts: [x]}\n"}};
  const auto e =
      load_error(kHead + "include: [sub.fml.yaml]\ncomponents:\n  - {id: c, prior: 1}\n", files);
  EXPECT_EQ(e.details.error_count(), 2U) << e.details.format_all();
  EXPECT_THAT(e.details.format_all(),
              HasSubstr("m.fml.yaml:6:13: error: component 'c': unknown key 'prior'"));
  EXPECT_THAT(e.details.format_all(),
              HasSubstr("sub.fml.yaml:2:13: error: component 'd': unknown key 'fualts'"));
}

TEST(FmlInclude, ErrorsPointIntoTheIncludedFile) {
  Files files = {
      {"dir/sub/part.fml.yaml",
       "components:\n  - id: c\n    faults: [f]\n    anomalies: [{id: a, causes: [ff]}]\n"}};
  const auto e = load_error(kHead + "include: [sub/part.fml.yaml]\n", files, "dir/m.fml.yaml");
  ASSERT_EQ(e.details.error_count(), 1U) << e.details.format_all();
  const auto& d = e.details.items().front();
  EXPECT_EQ(d.location.file, "dir/sub/part.fml.yaml");
  EXPECT_EQ(d.location.line, 4U);
  EXPECT_EQ(d.location.column, 34U);
  EXPECT_THAT(d.message, HasSubstr("unknown cause 'ff'"));
}

TEST(FmlInclude, SyntaxErrorInAnIncludedFileIsAParseError) {
  Files files = {{"part.fml.yaml", "components: [\n"}};
  const auto e = load_error(kHead + "include: [part.fml.yaml]\n", files);
  EXPECT_EQ(e.kind, core::ErrorKind::parse);
  ASSERT_FALSE(e.details.empty());
  EXPECT_EQ(e.details.items().front().location.file, "part.fml.yaml");
}

TEST(FmlInclude, CycleIsReportedWithItsPath) {
  Files files = {{"a.fml.yaml", "include: [b.fml.yaml]\n"},
                 {"b.fml.yaml", "include: [a.fml.yaml]\n"}};
  const auto e = load_error(kHead + "include: [a.fml.yaml]\n", files);
  EXPECT_EQ(e.kind, core::ErrorKind::invalid);
  EXPECT_THAT(
      e.details.format_all(),
      HasSubstr("b.fml.yaml:1:11: error: include cycle: a.fml.yaml → b.fml.yaml → a.fml.yaml"));
}

TEST(FmlInclude, IncludingTheRootIsACycle) {
  Files files = {{"a.fml.yaml", "include: [m.fml.yaml]\n"}};
  const auto e = load_error(kHead + "include: [a.fml.yaml]\n", files);
  EXPECT_THAT(e.details.format_all(),
              HasSubstr("include cycle: m.fml.yaml → a.fml.yaml → m.fml.yaml"));
}

TEST(FmlInclude, ModesOnlyInTheRootFile) {
  Files files = {{"a.fml.yaml", "modes: [x]\n"}};
  const auto e = load_error(kHead + "include: [a.fml.yaml]\n", files);
  EXPECT_THAT(e.details.format_all(),
              HasSubstr("a.fml.yaml:1:1: error: 'modes' may only be given in the root file"));
}

TEST(FmlInclude, IncludedElementsJoinTheModel) {
  Files files = {{"a.fml.yaml",
                  "components: [{id: x, faults: [f], tests: [{id: t, causes: [f]}]}]\n"
                  "functions: [{id: g, implemented_by: [x]}]\n"}};
  auto r = load_model_text(kHead + "include: [a.fml.yaml]\n", "m.fml.yaml", nullptr,
                           memory_reader(files));
  ASSERT_TRUE(r.has_value()) << r.error().details.format_all();
  EXPECT_EQ(r->model.faults.size(), 1U);
  EXPECT_EQ(r->model.functions.size(), 1U);
  EXPECT_EQ(r->model.fault_functions[0].lost, std::vector<std::size_t>{0});
}

TEST(FmlLoad, UnreadableFileIsUnreadable) {
  auto r = load_compiled_model("/nonexistent/dir/model.fml.yaml");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, core::ErrorKind::unreadable);
}

TEST(FmlLoad, HostileAliasesStayBounded) {
  // Each level names the previous one twice: 2^30 elements if walked naively.
  std::string text = kHead + "functions:\n  - &a0 {id: c}\n";
  for (int i = 1; i <= 30; ++i)
    text += "  - &a" + std::to_string(i) + " {id: c, components: [*a" + std::to_string(i - 1) +
            ", *a" + std::to_string(i - 1) + "]}\n";
  text += "components: [*a30]\n";
  auto r = load_model_text(text, "m.fml.yaml", nullptr, memory_reader({}));
  ASSERT_FALSE(r.has_value());
  EXPECT_THAT(r.error().details.format_all(), HasSubstr("too many YAML elements"));
}

}  // namespace
}  // namespace haven::fml
