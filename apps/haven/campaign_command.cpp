// haven campaign SCENARIO --runs N --seed S [--jobs J] [--shard K/M] [--out RESULTS.jsonl]:
// many closed-loop flights of random variations of one scenario (haven/loop/campaign.hpp), one
// JSON line per run and a summary. Exit 1 when a run ended unsafe or a validator violation was
// found (the campaign's negative verdict), 2 for bad input.
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "apps/haven/command.hpp"
#include "haven/loop/campaign.hpp"
#include "haven/sim/scenario.hpp"

namespace haven::app {
namespace {

struct Options {
  std::string scenario;
  std::size_t runs = 50;
  std::uint64_t seed = 1;
  std::size_t jobs = 1;
  std::string shard = "1/1";
  std::string out;
  bool json = false;
  std::optional<std::size_t> only_run;
};

std::string ms(std::optional<double> s) {
  return s ? fmt::format("{:.2f} ms", *s * 1000) : std::string("-");
}

int campaign(const Options& opts) {
  auto scenario = sim::load_scenario(opts.scenario);
  if (!scenario) return report(scenario.error());
  auto shard = loop::parse_shard(opts.shard);
  if (!shard) return report(shard.error());
  if (opts.runs == 0)
    return report(core::Error{core::ErrorKind::usage, "--runs: expected at least 1 run", {}});

  loop::CampaignOptions options;
  options.runs = opts.runs;
  options.seed = opts.seed;
  options.jobs = opts.jobs;
  options.shard = *shard;
  options.wall_clock_s = steady_clock_s;
  if (opts.only_run) {  // replay one run of the campaign
    if (*opts.only_run >= opts.runs)
      return report(core::Error{
          core::ErrorKind::usage,
          fmt::format("--run {}: the campaign has runs 0…{}", *opts.only_run, opts.runs - 1),
          {}});
    options.shard = {*opts.only_run, opts.runs};
  }
  const bool tty = isatty(STDERR_FILENO) != 0;
  if (tty) {
    options.progress = [](std::size_t done, std::size_t total) {
      const std::size_t width = 30, filled = total ? done * width / total : width;
      fmt::print(stderr, "\r[{}{}] {}/{}", std::string(filled, '#'),
                 std::string(width - filled, ' '), done, total);
      if (done == total) fmt::print(stderr, "\n");
    };
  }
  const auto result = loop::run_campaign(*scenario, options);
  const auto summary = loop::summarize(result);

  std::string lines;
  for (const auto& r : result.records) lines += loop::to_json_line(r) + "\n";
  if (!opts.out.empty()) {
    if (int rc = write_output(opts.out, lines); rc != 0) return rc;
  }

  const std::string replay = fmt::format("haven campaign {} --runs {} --seed {} --run",
                                         opts.scenario, opts.runs, opts.seed);
  if (opts.json) {
    nlohmann::json j;
    j["format"] = "haven.campaign-summary";
    j["version"] = 1;
    j["scenario"] = scenario->name;
    j["seed"] = opts.seed;
    j["runs"] = summary.runs;
    j["outcomes"] = summary.outcomes;
    j["validator_violations"] = summary.validator_violations;
    j["unsafe_runs"] = summary.unsafe_runs;
    // Wall-clock figures of this machine: the one part of the output that is not repeatable.
    j["decision_latency_ms"] = {
        {"p50", summary.latency_p50_s ? nlohmann::json(*summary.latency_p50_s * 1000) : nullptr},
        {"p99", summary.latency_p99_s ? nlohmann::json(*summary.latency_p99_s * 1000) : nullptr},
        {"max", summary.latency_max_s ? nlohmann::json(*summary.latency_max_s * 1000) : nullptr}};
    fmt::print("{}\n", j.dump(2));
  } else {
    if (opts.out.empty() || opts.only_run) fmt::print("{}", lines);
    fmt::print("campaign {} (seed {}, shard {}/{}): {} runs\n", scenario->name, opts.seed,
               options.shard.index + 1, options.shard.count, summary.runs);
    for (const auto& [outcome, n] : summary.outcomes)
      fmt::print("  {:<17} {:>6}  {:5.1f} %\n", outcome, n,
                 summary.runs ? 100.0 * n / summary.runs : 0.0);
    fmt::print("  validator violations: {}\n", summary.validator_violations);
    fmt::print("  decision latency: p50 {}, p99 {}, max {}\n", ms(summary.latency_p50_s),
               ms(summary.latency_p99_s), ms(summary.latency_max_s));
    for (auto run : summary.unsafe_runs)
      fmt::print("  unsafe: run {} — replay: {} {}\n", run, replay, run);
  }
  return summary.unsafe_runs.empty() ? 0 : 1;
}

const bool kRegistered = register_command(
    "campaign", "Fly many random variations of a scenario and summarise the outcomes",
    [](CLI::App& cmd, Action& action) {
      auto opts = std::make_shared<Options>();
      cmd.add_option("scenario", opts->scenario, "Scenario file (docs/formats/scenario.md)")
          ->required();
      cmd.add_option("--runs", opts->runs, "Number of runs (default 50)");
      cmd.add_option("--seed", opts->seed, "Campaign seed: run i's variation comes from (seed, i)");
      cmd.add_option("--jobs", opts->jobs, "Runs flown in parallel (default 1)")
          ->check(CLI::Range(1, 64));
      cmd.add_option("--shard", opts->shard,
                     "K/M: fly only runs i with i mod M = K-1 (a job array's share)");
      cmd.add_option("--out", opts->out, "Write one JSON line per run to this file");
      cmd.add_option("--run", opts->only_run, "Replay only this run of the campaign");
      cmd.add_flag("--json", opts->json, "Print the summary as JSON");
      cmd.callback([&action, opts] { action = [opts] { return campaign(*opts); }; });
    });

}  // namespace
}  // namespace haven::app
