#include "haven/loop/campaign.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numbers>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "haven/sim/random.hpp"

namespace haven::loop {

namespace {

// Rounded to 1/per_unit (e.g. per_unit 1000: milliseconds). Dividing by an integer scale keeps
// the printed decimals short (195.2, not 195.20000000000002).
double round_to(double v, double per_unit) { return std::round(v * per_unit) / per_unit; }

// One random fault of the kinds the sim can inject, at `at_s`, with a random severity.
sim::TruthFault draw_fault(sim::Rng& rng, double at_s, std::string& text) {
  sim::TruthFault f;
  f.at_s = round_to(at_s, 10);
  f.sensor.start_s = f.at_s;
  const auto sensor = [&](sim::Sensor s, sim::SensorFaultKind k) {
    f.kind = sim::TruthFaultKind::sensor;
    f.sensor.sensor = s;
    f.sensor.kind = k;
  };
  switch (static_cast<int>(rng.uniform() * 8)) {
    case 0:
      sensor(sim::Sensor::lidar, sim::SensorFaultKind::stuck);
      text = fmt::format("lidar stuck at {:.1f} s", f.at_s);
      break;
    case 1:
      sensor(sim::Sensor::lidar, sim::SensorFaultKind::dropout);
      text = fmt::format("lidar dropout at {:.1f} s", f.at_s);
      break;
    case 2:
      sensor(sim::Sensor::baro, sim::SensorFaultKind::bias);
      f.sensor.magnitude = round_to(rng.uniform(2, 8), 100);
      text = fmt::format("baro bias {:.2f} m at {:.1f} s", f.sensor.magnitude, f.at_s);
      break;
    case 3:
      sensor(sim::Sensor::baro, sim::SensorFaultKind::drift);
      f.sensor.rate_per_s = round_to(rng.uniform(0.05, 0.5), 1000);
      text = fmt::format("baro drift {:.3f} m/s at {:.1f} s", f.sensor.rate_per_s, f.at_s);
      break;
    case 4:
      sensor(sim::Sensor::gps, sim::SensorFaultKind::bias);
      f.sensor.magnitude = round_to(rng.uniform(2, 10), 100);
      text = fmt::format("gps bias {:.2f} m at {:.1f} s", f.sensor.magnitude, f.at_s);
      break;
    case 5:
      sensor(sim::Sensor::gps, sim::SensorFaultKind::noise);
      f.sensor.magnitude = round_to(rng.uniform(1, 4), 100);
      text = fmt::format("gps noise {:.2f} m at {:.1f} s", f.sensor.magnitude, f.at_s);
      break;
    case 6:
      f.kind = sim::TruthFaultKind::battery_weak;
      f.capacity_factor = round_to(rng.uniform(0.3, 0.8), 100);
      f.resistance_factor = round_to(rng.uniform(1.0, 2.0), 100);
      text = fmt::format("battery weak ×{:.2f} capacity at {:.1f} s", f.capacity_factor, f.at_s);
      break;
    default:
      f.kind = sim::TruthFaultKind::motor_loss;
      text = fmt::format("motor lost at {:.1f} s", f.at_s);
      break;
  }
  return f;
}

}  // namespace

Variation draw_variation(std::uint64_t campaign_seed, std::size_t run_index) {
  sim::Rng rng = sim::Rng(campaign_seed).fork(run_index);
  Variation v;
  v.sim_seed = rng.next();
  v.start_soc_fraction = round_to(rng.uniform(0.55, 0.97), 1000);
  const double wind_mps = round_to(rng.uniform(0, 5), 100);
  const double from_rad = rng.uniform(0, 2 * std::numbers::pi);
  v.wind = {round_to(wind_mps * std::sin(from_rad), 100),
            round_to(wind_mps * std::cos(from_rad), 100)};
  std::vector<std::string> parts;
  if (rng.uniform() >= 0.1) {  // one run in ten flies without a fault
    std::string text;
    const double first_s = rng.uniform(40, 300);
    v.faults.push_back(draw_fault(rng, first_s, text));
    parts.push_back(text);
    if (rng.uniform() < 0.2) {  // and one in five of the others gets a second one later
      v.faults.push_back(draw_fault(rng, first_s + rng.uniform(20, 150), text));
      parts.push_back("then " + text);
    }
  } else {
    parts.push_back("no fault");
  }
  parts.push_back(fmt::format("start charge {:.0f} %", v.start_soc_fraction * 100));
  parts.push_back(fmt::format("wind {:.2f} m/s", wind_mps));
  for (const auto& p : parts) v.description += (v.description.empty() ? "" : "; ") + p;
  return v;
}

sim::Scenario apply(const sim::Scenario& base, const Variation& variation) {
  sim::Scenario s = base;
  s.seed = variation.sim_seed;
  s.start_soc_fraction = variation.start_soc_fraction;
  s.wind = variation.wind;
  s.faults = variation.faults;
  std::stable_sort(s.faults.begin(), s.faults.end(),
                   [](const auto& a, const auto& b) { return a.at_s < b.at_s; });
  return s;
}

std::string to_json_line(const RunRecord& r) {
  nlohmann::ordered_json j;  // keys in the documented order
  j["run"] = r.run;
  j["variation"] = r.variation.description;
  j["sim_seed"] = r.variation.sim_seed;
  j["outcome"] = r.error.empty() ? std::string(to_string(r.outcome)) : "error";
  j["site"] = r.site;
  j["end_t_s"] = round_to(r.end_t_s, 1000);
  j["final_soc"] = round_to(r.final_soc, 10000);
  j["decisions"] = r.decisions;
  j["validator_violations"] = r.validator_violations;
  if (!r.error.empty()) j["error"] = r.error;
  return j.dump();
}

core::Result<Shard> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const auto bad = [&] {
    return core::fail(core::ErrorKind::usage,
                      fmt::format("--shard '{}': expected K/M with 1 ≤ K ≤ M (e.g. 3/8)", text));
  };
  if (slash == std::string::npos) return bad();
  std::size_t k = 0, m = 0;
  try {
    std::size_t used = 0;
    k = std::stoul(text.substr(0, slash), &used);
    if (used != slash) return bad();
    const std::string rest = text.substr(slash + 1);
    m = std::stoul(rest, &used);
    if (used != rest.size()) return bad();
  } catch (const std::exception&) {
    return bad();
  }
  if (k < 1 || m < 1 || k > m) return bad();
  return Shard{k - 1, m};
}

CampaignResult run_campaign(const sim::Scenario& base, const CampaignOptions& options) {
  std::vector<std::size_t> indices;
  const std::size_t count = std::max<std::size_t>(options.shard.count, 1);
  for (std::size_t i = 0; i < options.runs; ++i)
    if (i % count == options.shard.index) indices.push_back(i);

  CampaignResult result;
  result.records.resize(indices.size());
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::size_t done = 0;
  const auto worker = [&] {
    for (std::size_t k = next++; k < indices.size(); k = next++) {
      RunRecord& record = result.records[k];
      record.run = indices[k];
      record.variation = draw_variation(options.seed, record.run);
      RunOptions run_options;
      run_options.wall_clock_s = options.wall_clock_s;
      auto run = fly(apply(base, record.variation), run_options);
      std::lock_guard lock(mutex);
      if (run) {
        record.outcome = run->outcome;
        record.site = run->site;
        record.end_t_s = run->end_t_s;
        record.final_soc = run->final_soc;
        record.decisions = run->decisions;
        record.validator_violations = run->validator_violations;
        result.latencies_s.insert(result.latencies_s.end(), run->decision_wall_s.begin(),
                                  run->decision_wall_s.end());
      } else {
        record.error = run.error().message;
      }
      ++done;
      if (options.progress) options.progress(done, indices.size());
    }
  };
  const std::size_t jobs = std::clamp<std::size_t>(options.jobs, 1, 64);
  std::vector<std::thread> threads;
  for (std::size_t t = 1; t < jobs; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  return result;
}

Summary summarize(const CampaignResult& result) {
  Summary s;
  s.runs = result.records.size();
  for (const auto& r : result.records) {
    ++s.outcomes[r.error.empty() ? std::string(to_string(r.outcome)) : "error"];
    s.validator_violations += r.validator_violations;
    if (r.error.empty() && (r.outcome == Outcome::unsafe || r.validator_violations > 0))
      s.unsafe_runs.push_back(r.run);
  }
  if (!result.latencies_s.empty()) {
    std::vector<double> l = result.latencies_s;
    std::sort(l.begin(), l.end());
    const auto at = [&](double q) {
      return l[std::min(l.size() - 1, static_cast<std::size_t>(std::ceil(q * l.size())) - 1)];
    };
    s.latency_p50_s = at(0.50);
    s.latency_p99_s = at(0.99);
    s.latency_max_s = l.back();
  }
  return s;
}

}  // namespace haven::loop
