#pragma once
// A deterministic random stream: xoshiro256** seeded by splitmix64, normals by Box–Muller.
// std::normal_distribution is implementation-defined, so campaigns would not replay across
// standard libraries; this does.
#include <cstdint>

namespace haven::sim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t next();
  double uniform();                          // [0, 1)
  double uniform(double low, double high);   // [low, high)
  double normal(double mean, double sigma);  // sigma ≥ 0

  // An independent stream for a sub-component (e.g. one sensor), derived from this seed.
  Rng fork(std::uint64_t stream) const;

 private:
  std::uint64_t seed_;
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace haven::sim
