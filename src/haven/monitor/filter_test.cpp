// One contract for every registered filter (house rule 7), then each filter's own behaviour.
#include "haven/monitor/filter.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::monitor {
namespace {

// Parameters that every filter accepts, in the order of its `param` arguments.
std::vector<double> good_params(const FilterKind& k) {
  std::vector<double> p;
  for (std::size_t i = 0; i < k.args.size(); ++i) {
    if (k.args[i] != ArgKind::param) continue;
    const std::string& n = k.arg_names[i];
    p.push_back(n == "n" ? 3 : n == "low" ? -1 : n == "high" ? 1 : n == "init" ? 1 : 0.5);
  }
  return p;
}

std::size_t signal_args(const FilterKind& k) {
  std::size_t n = 0;
  for (ArgKind a : k.args) n += a != ArgKind::param;
  return n;
}

Sample random_sample(bool boolean) {
  const int kind = *rc::gen::weightedElement<int>({{8, 0}, {1, 1}, {1, 2}});
  if (kind == 1) return {0, Status::stale};
  if (kind == 2) return {0, Status::error};
  if (boolean) return {static_cast<double>(*rc::gen::inRange(0, 2)), Status::ok};
  return {*rc::gen::inRange(-300, 300) / 10.0, Status::ok};
}

class FilterContract : public ::testing::TestWithParam<std::string> {
 protected:
  const FilterKind& kind() const { return *find_filter(GetParam()); }
};

TEST_P(FilterContract, IsDeterministicAndItsOkOutputsAreWellFormed) {
  const FilterKind& k = kind();
  const auto params = good_params(k);
  const bool ok = rc::check(k.name, [&] {
    auto a = k.make(params);
    auto b = k.make(params);
    RC_ASSERT(a.has_value());
    const int steps = *rc::gen::inRange(1, 40);
    bool bool_input = false;
    for (std::size_t i = 0; i < k.args.size(); ++i)
      if (k.args[i] == ArgKind::any) bool_input = *rc::gen::inRange(0, 2) == 1;
    for (int s = 0; s < steps; ++s) {
      std::vector<Sample> in;
      for (std::size_t i = 0; i < k.args.size(); ++i) {
        if (k.args[i] == ArgKind::param) continue;
        in.push_back(random_sample(k.args[i] == ArgKind::boolean ||
                                   (k.args[i] == ArgKind::any && bool_input)));
      }
      const Sample x = (*a)->step(in);
      const Sample y = (*b)->step(in);
      RC_ASSERT(x.status == y.status);
      if (x.status == Status::ok) {
        RC_ASSERT(x.value == y.value);
        RC_ASSERT(!std::isnan(x.value));
        const bool bool_out = k.output == OutputKind::boolean ||
                              (k.output == OutputKind::same_as_input && bool_input);
        if (bool_out) RC_ASSERT(x.value == 0.0 || x.value == 1.0);
      }
    }
  });
  EXPECT_TRUE(ok);
}

TEST_P(FilterContract, InputsAllStaleOrInErrorGiveNoOkOutput) {
  const FilterKind& k = kind();
  const auto params = good_params(k);
  for (Status bad : {Status::stale, Status::error}) {
    auto f = k.make(params);
    ASSERT_TRUE(f.has_value());
    const std::vector<Sample> good(signal_args(k), Sample{1, Status::ok});
    for (int s = 0; s < 5; ++s) (*f)->step(good);
    const std::vector<Sample> in(signal_args(k), Sample{0, bad});
    const std::size_t memory = k.memory_steps(params);
    for (std::size_t s = 0; s < memory; ++s) (*f)->step(in);
    for (int s = 0; s < 5; ++s) {
      const Sample out = (*f)->step(in);
      EXPECT_EQ(out.status, bad) << k.name << ": an input "
                                 << (bad == Status::stale ? "stale" : "in error")
                                 << " must give the same (error beats stale)";
    }
  }
}

TEST_P(FilterContract, IsDescribedForUsers) {
  const FilterKind& k = kind();
  EXPECT_FALSE(k.summary.empty());
  EXPECT_EQ(k.args.size(), k.arg_names.size());
  EXPECT_GT(signal_args(k), 0u);
}

INSTANTIATE_TEST_SUITE_P(Registered, FilterContract, ::testing::ValuesIn(filter_names()));

std::vector<Sample> run(const std::string& name, std::vector<double> params,
                        const std::vector<std::vector<Sample>>& inputs) {
  auto f = find_filter(name)->make(params);
  EXPECT_TRUE(f.has_value());
  std::vector<Sample> out;
  for (const auto& in : inputs) out.push_back((*f)->step(in));
  return out;
}

Sample ok(double v) { return {v, Status::ok}; }

TEST(Filters, MovingAverageIsStaleUntilTheWindowFillsThenTheMean) {
  auto out =
      run("movavg", {3},
          {{ok(1)}, {ok(2)}, {ok(3)}, {ok(7)}, {{0, Status::stale}}, {ok(1)}, {ok(1)}, {ok(1)}});
  EXPECT_EQ(out[1].status, Status::stale);
  EXPECT_DOUBLE_EQ(out[2].value, 2.0);
  EXPECT_DOUBLE_EQ(out[3].value, 4.0);
  EXPECT_EQ(out[4].status, Status::stale);
  EXPECT_EQ(out[6].status, Status::stale);  // the stale sample is still in the window
  EXPECT_DOUBLE_EQ(out[7].value, 1.0);
}

TEST(Filters, RateOfChangeIsTheStepDifference) {
  auto out = run("rate", {}, {{ok(1)}, {ok(4)}, {ok(2)}});
  EXPECT_EQ(out[0].status, Status::stale);
  EXPECT_DOUBLE_EQ(out[1].value, 3);
  EXPECT_DOUBLE_EQ(out[2].value, -2);
}

TEST(Filters, HysteresisHoldsBetweenItsThresholds) {
  auto out = run("hyst", {1, 2}, {{ok(1.5)}, {ok(2.5)}, {ok(1.5)}, {ok(0.5)}, {ok(1.9)}});
  EXPECT_EQ(out[0].status, Status::stale);  // no decision yet
  EXPECT_EQ(out[1].value, 1);
  EXPECT_EQ(out[2].value, 1);
  EXPECT_EQ(out[3].value, 0);
  EXPECT_EQ(out[4].value, 0);
}

TEST(Filters, PrevGivesInitThenThePreviousSample) {
  auto out = run("prev", {7}, {{ok(1)}, {ok(2)}, {{0, Status::error}}, {ok(3)}});
  EXPECT_DOUBLE_EQ(out[0].value, 7);
  EXPECT_DOUBLE_EQ(out[1].value, 1);
  EXPECT_DOUBLE_EQ(out[2].value, 2);
  EXPECT_EQ(out[3].status, Status::error);
}

TEST(Filters, ThresholdAndDifference) {
  auto t = run("threshold", {2}, {{ok(2)}, {ok(2.1)}});
  EXPECT_EQ(t[0].value, 0);
  EXPECT_EQ(t[1].value, 1);
  auto d = run("diff", {}, {{ok(5), ok(2)}, {ok(1), {0, Status::stale}}});
  EXPECT_DOUBLE_EQ(d[0].value, 3);
  EXPECT_EQ(d[1].status, Status::stale);
}

TEST(Filters, BaselineHoldsTheValueAtTheRisingEdge) {
  auto out = run("baseline", {},
                 {{ok(1), ok(0)}, {ok(2), ok(1)}, {ok(5), ok(1)}, {ok(6), ok(0)}, {ok(7), ok(1)}});
  EXPECT_EQ(out[0].status, Status::stale);
  EXPECT_DOUBLE_EQ(out[1].value, 2);
  EXPECT_DOUBLE_EQ(out[2].value, 2);
  EXPECT_EQ(out[3].status, Status::stale);
  EXPECT_DOUBLE_EQ(out[4].value, 7);
}

TEST(Filters, BadParametersAreRefused) {
  EXPECT_FALSE(find_filter("movavg")->make(std::vector<double>{0}).has_value());
  EXPECT_FALSE(find_filter("movavg")->make(std::vector<double>{2.5}).has_value());
  EXPECT_FALSE(find_filter("hyst")->make(std::vector<double>{2, 2}).has_value());
}

}  // namespace
}  // namespace haven::monitor
