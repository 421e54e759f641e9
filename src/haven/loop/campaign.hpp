#pragma once
// Campaigns (issue 8): many closed-loop runs of one scenario, each a random variation of it —
// which fault, when and how bad, the wind, the starting charge, sometimes a second fault. Run i
// of a campaign with seed S is the same wherever it runs: its variation comes from (S, i) alone,
// so shards of a cluster's job array (runs i ≡ K−1 mod M) merge, sorted by run index, into
// exactly the results of a single run.
//
// Per run the result is deterministic; the wall time of each decision is measured separately
// (`latencies_s`) and never enters the per-run record.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/loop/closed_loop.hpp"
#include "haven/sim/scenario.hpp"

namespace haven::loop {

// What run i changes in the scenario (the scenario's own faults are replaced).
struct Variation {
  std::uint64_t sim_seed = 0;
  double start_soc_fraction = 0.95;
  sim::Wind wind;
  std::vector<sim::TruthFault> faults;  // sorted by time; may be empty (a nominal run)
  std::string description;              // "lidar stuck at 143 s; wind 2.1 m/s"
};

Variation draw_variation(std::uint64_t campaign_seed, std::size_t run_index);
sim::Scenario apply(const sim::Scenario& base, const Variation& variation);

struct RunRecord {
  std::size_t run = 0;
  Variation variation;
  Outcome outcome = Outcome::timeout;
  std::string site;
  double end_t_s = 0;
  double final_soc = 0;
  std::size_t decisions = 0;
  std::size_t validator_violations = 0;
  std::string error;  // the run could not be set up (then outcome stays timeout)
};

// One JSON line (docs/formats/campaign.md), the same bytes for the same run.
std::string to_json_line(const RunRecord& record);

struct Shard {
  std::size_t index = 0;  // 0-based
  std::size_t count = 1;
};
// "K/M" with 1 ≤ K ≤ M.
core::Result<Shard> parse_shard(const std::string& text);

struct CampaignOptions {
  std::size_t runs = 50;
  std::uint64_t seed = 1;
  std::size_t jobs = 1;
  Shard shard;
  std::function<double()> wall_clock_s;                               // latency figures, optional
  std::function<void(std::size_t done, std::size_t total)> progress;  // calls serialised
};

struct CampaignResult {
  std::vector<RunRecord> records;   // this shard's runs, by run index
  std::vector<double> latencies_s;  // every decision's wall time (when a clock is given)
};

CampaignResult run_campaign(const sim::Scenario& base, const CampaignOptions& options);

struct Summary {
  std::size_t runs = 0;
  std::map<std::string, std::size_t> outcomes;  // by to_string(Outcome), plus "error"
  std::size_t validator_violations = 0;
  std::vector<std::size_t> unsafe_runs;  // run indices, to replay
  std::optional<double> latency_p50_s, latency_p99_s, latency_max_s;
};
Summary summarize(const CampaignResult& result);

}  // namespace haven::loop
