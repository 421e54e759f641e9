// Campaigns: variations are a function of (seed, run) alone, shards merge into the single run,
// and a small campaign over the S1000 case study ends with zero validator violations.
#include "haven/loop/campaign.hpp"

#include <algorithm>
#include <string>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include "haven/sim/scenario.hpp"

namespace haven::loop {
namespace {

sim::Scenario case_study() {
  auto s = sim::load_scenario(std::string(HAVEN_SOURCE_DIR) + "/examples/s1000/scenario.yaml");
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message);
  return s ? *s : sim::Scenario{};
}

RC_GTEST_PROP(CampaignProperty, AVariationDependsOnlyOnSeedAndRunIndex,
              (std::uint64_t seed, std::uint16_t run)) {
  const auto a = draw_variation(seed, run);
  const auto b = draw_variation(seed, run);
  RC_ASSERT(a.description == b.description);
  RC_ASSERT(a.sim_seed == b.sim_seed);
  RC_ASSERT(a.faults.size() == b.faults.size());
  RC_ASSERT(a.start_soc_fraction >= 0.55 && a.start_soc_fraction <= 0.97);
  for (std::size_t i = 0; i < a.faults.size(); ++i) {
    RC_ASSERT(a.faults[i].at_s == b.faults[i].at_s);
    RC_ASSERT(a.faults[i].at_s >= 40.0);
  }
  RC_ASSERT(a.faults.size() <= 2u);
}

TEST(Campaign, ApplyReplacesFaultsSeedChargeAndWindAndKeepsTheRest) {
  const auto base = case_study();
  const auto v = draw_variation(7, 3);
  const auto s = apply(base, v);
  EXPECT_EQ(s.seed, v.sim_seed);
  EXPECT_EQ(s.start_soc_fraction, v.start_soc_fraction);
  EXPECT_EQ(s.wind.east_mps, v.wind.east_mps);
  EXPECT_EQ(s.faults.size(), v.faults.size());
  EXPECT_TRUE(std::is_sorted(s.faults.begin(), s.faults.end(),
                             [](const auto& a, const auto& b) { return a.at_s < b.at_s; }));
  EXPECT_EQ(s.model, base.model);
  EXPECT_EQ(s.world, base.world);
}

TEST(Campaign, ShardsParseAndRejectNonsense) {
  auto s = parse_shard("3/8");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 2u);
  EXPECT_EQ(s->count, 8u);
  for (const char* bad : {"", "3", "0/4", "5/4", "a/b", "1/0", "1/4x", "-1/4"})
    EXPECT_FALSE(parse_shard(bad)) << bad;
}

// The campaign of `make test`: short flights (the variations' faults fall in the first 300 s,
// so 360 s of flight see them all answered) on 2 threads; the shards of the same campaign,
// merged, give the same records byte for byte.
TEST(Campaign, ASmallCampaignHasNoValidatorViolationsAndShardsMergeIntoIt) {
  auto base = case_study();
  base.duration_s = 360;
  CampaignOptions options;
  options.runs = 50;
  options.seed = 20261213;
  options.jobs = 2;
  const auto whole = run_campaign(base, options);
  ASSERT_EQ(whole.records.size(), options.runs);
  const auto summary = summarize(whole);
  EXPECT_EQ(summary.validator_violations, 0u);
  EXPECT_TRUE(summary.unsafe_runs.empty());
  EXPECT_EQ(summary.outcomes.count("error"), 0u);
  std::vector<std::string> single;
  for (const auto& r : whole.records) single.push_back(to_json_line(r));

  std::vector<std::pair<std::size_t, std::string>> merged;
  for (std::size_t k = 0; k < 3; ++k) {
    CampaignOptions shard = options;
    shard.jobs = 2;
    shard.shard = {k, 3};
    for (const auto& r : run_campaign(base, shard).records)
      merged.emplace_back(r.run, to_json_line(r));
  }
  std::sort(merged.begin(), merged.end());
  ASSERT_EQ(merged.size(), single.size());
  for (std::size_t i = 0; i < single.size(); ++i) EXPECT_EQ(merged[i].second, single[i]);
}

}  // namespace
}  // namespace haven::loop
