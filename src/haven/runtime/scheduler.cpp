#include "haven/runtime/scheduler.hpp"

#include <algorithm>
#include <cmath>

namespace haven::runtime {

void Scheduler::add(std::string name, double period_s, double phase_s,
                    std::function<void(double t_s)> app) {
  const auto to_ticks = [&](double s) {
    return static_cast<std::uint64_t>(std::llround(std::max(0.0, s) / base_period_s_));
  };
  apps_.push_back({std::move(name), std::max<std::uint64_t>(1, to_ticks(period_s)),
                   to_ticks(phase_s), std::move(app)});
}

RunEnd Scheduler::run(double t_end_s, const std::function<bool()>& stop,
                      const std::function<void(double t_s)>& pace) {
  const auto end_tick = static_cast<std::uint64_t>(std::floor(t_end_s / base_period_s_ + 1e-9));
  while (tick_ <= end_tick) {
    const double t = now_s();
    if (pace) pace(t);
    for (const auto& app : apps_) {
      if (tick_ >= app.phase_ticks && (tick_ - app.phase_ticks) % app.period_ticks == 0) app.run(t);
    }
    ++tick_;
    if (stop && stop()) return RunEnd::stopped;
  }
  return RunEnd::reached_end_time;
}

}  // namespace haven::runtime
