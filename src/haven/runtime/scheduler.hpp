#pragma once
// A cyclic executive over integer ticks (no floating-point drift): tick k is at k·base_period_s.
// An app with period N ticks and phase p runs at every tick k with k ≥ p and (k − p) mod N = 0,
// in the order apps were added. Time is the caller's: `run` advances a simulated clock and calls
// `pace(t_s)` before each tick — a no-op in simulation, a sleep-until in live use.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace haven::runtime {

enum class RunEnd { reached_end_time, stopped };

class Scheduler {
 public:
  explicit Scheduler(double base_period_s) : base_period_s_(base_period_s) {}

  // period_s and phase_s are rounded to whole ticks (at least one tick for the period).
  void add(std::string name, double period_s, double phase_s, std::function<void(double t_s)> app);

  // Runs ticks from the current one until t_end_s (inclusive) or until `stop()` returns true
  // after a tick.
  RunEnd run(double t_end_s, const std::function<bool()>& stop = {},
             const std::function<void(double t_s)>& pace = {});

  double now_s() const { return static_cast<double>(tick_) * base_period_s_; }
  std::uint64_t tick() const { return tick_; }
  double base_period_s() const { return base_period_s_; }

 private:
  struct App {
    std::string name;
    std::uint64_t period_ticks;
    std::uint64_t phase_ticks;
    std::function<void(double)> run;
  };
  double base_period_s_;
  std::uint64_t tick_ = 0;
  std::vector<App> apps_;
};

}  // namespace haven::runtime
