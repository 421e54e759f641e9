#include "haven/sim/random.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace haven::sim {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    EXPECT_EQ(x, b.next());
    differs |= x != c.next();
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, NormalHasTheRequestedMomentsOnALongStream) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal(3.0, 2.0);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 3.0, 0.02);
  EXPECT_NEAR(std::sqrt(var), 2.0, 0.02);
}

TEST(Rng, UniformStaysInItsInterval) {
  Rng rng(1);
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.uniform(-1.5, 2.5);
    ASSERT_GE(u, -1.5);
    ASSERT_LT(u, 2.5);
  }
}

TEST(Rng, ForkedStreamsDifferFromEachOther) {
  Rng root(5);
  Rng a = root.fork(1), b = root.fork(2), a2 = root.fork(1);
  EXPECT_NE(a.next(), b.next());
  Rng a3 = root.fork(1);
  EXPECT_EQ(a2.next(), a3.next());
}

}  // namespace
}  // namespace haven::sim
