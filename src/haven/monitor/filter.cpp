#include "haven/monitor/filter.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace haven::monitor {

std::string_view to_string(Truth t) {
  switch (t) {
    case Truth::no: return "false";
    case Truth::yes: return "true";
    case Truth::unknown: return "unknown";
  }
  return "unknown";
}

std::string_view to_string(SignalType t) {
  switch (t) {
    case SignalType::boolean: return "bool";
    case SignalType::integer: return "int";
    case SignalType::real: return "float";
  }
  return "float";
}

std::string_view to_string(LcState s) {
  switch (s) {
    case LcState::false_state: return "FALSE";
    case LcState::true_state: return "TRUE";
    case LcState::error: return "ERROR";
    case LcState::stale: return "STALE";
  }
  return "STALE";
}

namespace {

Status worst(Status a, Status b) { return std::max(a, b); }

Sample checked(double v) {
  if (std::isnan(v)) return {0, Status::error};
  return {v, Status::ok};
}

// Mean of the last n samples; stale until n steps have been seen; a stale or erroneous sample
// in the window makes the mean stale or erroneous until it leaves the window.
class MovingAverage final : public Filter {
 public:
  explicit MovingAverage(std::size_t n) : window_(n) {}
  Sample step(std::span<const Sample> in) override {
    const Sample s = in[0];
    const std::size_t slot = static_cast<std::size_t>(count_ % window_.size());
    if (count_ >= window_.size()) forget(window_[slot]);
    window_[slot] = s;
    if (s.status == Status::ok) {
      sum_ += s.value;
    } else if (s.status == Status::stale) {
      ++stale_;
    } else {
      ++error_;
    }
    ++count_;
    // Re-sum every window length: keeps floating-point drift bounded over long traces.
    if (count_ % (window_.size() * 64) == 0) resum();
    if (error_ > 0) return {0, Status::error};
    if (stale_ > 0 || count_ < window_.size()) return {0, Status::stale};
    return checked(sum_ / static_cast<double>(window_.size()));
  }

 private:
  void forget(Sample old) {
    if (old.status == Status::ok) {
      sum_ -= old.value;
    } else if (old.status == Status::stale) {
      --stale_;
    } else {
      --error_;
    }
  }
  void resum() {
    sum_ = 0;
    for (const Sample& s : window_)
      if (s.status == Status::ok) sum_ += s.value;
  }
  std::vector<Sample> window_;
  std::uint64_t count_ = 0;
  double sum_ = 0;
  std::size_t stale_ = 0, error_ = 0;
};

// Change per step (per second at the 1 Hz monitor clock): x[k] - x[k-1]; stale at the first step.
class RateOfChange final : public Filter {
 public:
  Sample step(std::span<const Sample> in) override {
    Sample out{0, worst(in[0].status, previous_.status)};
    if (out.status == Status::ok) out = checked(in[0].value - previous_.value);
    previous_ = in[0];
    return out;
  }

 private:
  Sample previous_{0, Status::stale};
};

class Difference final : public Filter {
 public:
  Sample step(std::span<const Sample> in) override {
    Status st = worst(in[0].status, in[1].status);
    if (st != Status::ok) return {0, st};
    return checked(in[0].value - in[1].value);
  }
};

// Hysteresis discretizer: true once x ≥ high, false once x ≤ low, unchanged in between;
// stale until the first decision.
class Hysteresis final : public Filter {
 public:
  Hysteresis(double low, double high) : low_(low), high_(high) {}
  Sample step(std::span<const Sample> in) override {
    if (in[0].status != Status::ok) return {0, in[0].status};
    if (in[0].value >= high_) {
      state_ = {1, Status::ok};
    } else if (in[0].value <= low_) {
      state_ = {0, Status::ok};
    }
    return state_;
  }

 private:
  double low_, high_;
  Sample state_{0, Status::stale};
};

class Threshold final : public Filter {
 public:
  explicit Threshold(double limit) : limit_(limit) {}
  Sample step(std::span<const Sample> in) override {
    if (in[0].status != Status::ok) return {0, in[0].status};
    return {in[0].value > limit_ ? 1.0 : 0.0, Status::ok};
  }

 private:
  double limit_;
};

// prev(init, x): the previous step's sample of x; `init` at the first step.
class Previous final : public Filter {
 public:
  explicit Previous(double init) : previous_{init, Status::ok} {}
  Sample step(std::span<const Sample> in) override {
    Sample out = previous_;
    previous_ = in[0];
    return out;
  }

 private:
  Sample previous_;
};

// baseline(x, en): the sample of x at the step `en` last became true, held while `en` stays
// true; stale while `en` is not true. Lets a formula say "rose by 3 m since the procedure began".
class Baseline final : public Filter {
 public:
  Sample step(std::span<const Sample> in) override {
    const Sample en = in[1];
    if (en.status != Status::ok) {
      active_ = false;
      return {0, en.status};
    }
    if (en.value == 0) {
      active_ = false;
      return {0, Status::stale};
    }
    if (!active_) {
      held_ = in[0];
      active_ = true;
    }
    return held_;
  }

 private:
  bool active_ = false;
  Sample held_{0, Status::stale};
};

template <typename F, typename... Args>
core::Result<std::unique_ptr<Filter>> make_filter(Args... args) {
  return std::unique_ptr<Filter>(std::make_unique<F>(args...));
}

bool whole_positive(double n) { return n >= 1 && n <= 1e6 && std::floor(n) == n; }

std::vector<FilterKind> build_kinds() {
  std::vector<FilterKind> k;
  auto none = [](std::span<const double>) -> std::size_t { return 0; };
  k.push_back({"baseline",
               "x at the step en last became true, held while en stays true (else stale)",
               {ArgKind::number, ArgKind::boolean},
               {"x", "en"},
               OutputKind::number,
               [](std::span<const double>) { return make_filter<Baseline>(); },
               none});
  k.push_back({"diff",
               "a - b",
               {ArgKind::number, ArgKind::number},
               {"a", "b"},
               OutputKind::number,
               [](std::span<const double>) { return make_filter<Difference>(); },
               none});
  k.push_back({"hyst",
               "hysteresis discretizer: true once x >= high, false once x <= low",
               {ArgKind::number, ArgKind::param, ArgKind::param},
               {"x", "low", "high"},
               OutputKind::boolean,
               [](std::span<const double> p) -> core::Result<std::unique_ptr<Filter>> {
                 if (!(p[0] < p[1]))
                   return core::fail(core::ErrorKind::parse,
                                     fmt::format("low ({}) must be below high ({})", p[0], p[1]));
                 return make_filter<Hysteresis>(p[0], p[1]);
               },
               none});
  k.push_back({"movavg",
               "mean of the last n samples (stale until n samples)",
               {ArgKind::number, ArgKind::param},
               {"x", "n"},
               OutputKind::number,
               [](std::span<const double> p) -> core::Result<std::unique_ptr<Filter>> {
                 if (!whole_positive(p[0]))
                   return core::fail(core::ErrorKind::parse,
                                     fmt::format("window n = {} must be a whole number from 1 to "
                                                 "1000000",
                                                 p[0]));
                 return make_filter<MovingAverage>(static_cast<std::size_t>(p[0]));
               },
               none});
  k.push_back({"prev",
               "the previous step's sample of x (init at the first step)",
               {ArgKind::param, ArgKind::any},
               {"init", "x"},
               OutputKind::same_as_input,
               [](std::span<const double> p) { return make_filter<Previous>(p[0]); },
               [](std::span<const double>) -> std::size_t { return 1; }});
  k.push_back({"rate",
               "change per step: x[k] - x[k-1] (stale at the first step)",
               {ArgKind::number},
               {"x"},
               OutputKind::number,
               [](std::span<const double>) { return make_filter<RateOfChange>(); },
               none});
  k.push_back({"threshold",
               "x > limit",
               {ArgKind::number, ArgKind::param},
               {"x", "limit"},
               OutputKind::boolean,
               [](std::span<const double> p) { return make_filter<Threshold>(p[0]); },
               none});
  std::sort(k.begin(), k.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return k;
}

}  // namespace

const std::vector<FilterKind>& filter_kinds() {
  static const std::vector<FilterKind> kinds = build_kinds();
  return kinds;
}

const FilterKind* find_filter(std::string_view name) {
  for (const auto& k : filter_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

std::vector<std::string> filter_names() {
  std::vector<std::string> out;
  for (const auto& k : filter_kinds()) out.push_back(k.name);
  return out;
}

}  // namespace haven::monitor
