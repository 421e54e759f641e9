#include "haven/core/bitset.hpp"

#include <set>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::core {
namespace {

Bitset from(std::size_t n, const std::set<std::size_t>& bits) {
  Bitset b(n);
  for (auto i : bits) b.set(i);
  return b;
}

TEST(Bitset, StartsEmptyAndCountsSetBits) {
  Bitset b(130);
  EXPECT_TRUE(b.none());
  b.set(0);
  b.set(64);
  b.set(129);
  EXPECT_EQ(b.count(), 3u);
  EXPECT_EQ(b.find_first(), 0u);
  EXPECT_EQ(b.find_next(1), 64u);
  EXPECT_EQ(b.find_next(65), 129u);
  EXPECT_EQ(b.find_next(130), Bitset::npos);
}

TEST(Bitset, SetAllLeavesNoBitsPastSize) {
  Bitset b(70);
  b.set_all();
  EXPECT_EQ(b.count(), 70u);
}

// The set algebra against std::set on random inputs.
RC_GTEST_PROP(Bitset, AgreesWithStdSet, ()) {
  const auto n = *rc::gen::inRange<std::size_t>(1, 300);
  auto element = rc::gen::inRange<std::size_t>(0, n);
  const auto xs = *rc::gen::container<std::set<std::size_t>>(element);
  const auto ys = *rc::gen::container<std::set<std::size_t>>(element);
  const Bitset a = from(n, xs), b = from(n, ys);
  std::set<std::size_t> uni = xs, inter, diff;
  uni.insert(ys.begin(), ys.end());
  for (auto x : xs) (ys.count(x) ? inter : diff).insert(x);
  RC_ASSERT((a | b) == from(n, uni));
  RC_ASSERT((a & b) == from(n, inter));
  RC_ASSERT((a - b) == from(n, diff));
  RC_ASSERT(a.intersects(b) == !inter.empty());
  RC_ASSERT(a.is_subset_of(b) == diff.empty());
  const auto idx = a.indices();
  RC_ASSERT(std::vector<std::size_t>(xs.begin(), xs.end()) == idx);
}

}  // namespace
}  // namespace haven::core
