#include "haven/core/did_you_mean.hpp"

#include <gtest/gtest.h>

namespace haven::core {
namespace {

TEST(DidYouMean, SuggestsTheClosestPlausibleName) {
  const std::vector<std::string> known{"lidar", "baro", "gps", "compass"};
  EXPECT_EQ(did_you_mean("lidr", known), "did you mean 'lidar'?");
  EXPECT_EQ(did_you_mean("compas", known), "did you mean 'compass'?");
  EXPECT_EQ(did_you_mean("propeller", known), "");
}

TEST(DidYouMean, EditDistanceIsLevenshtein) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("same", "same"), 0u);
  EXPECT_EQ(edit_distance("atuo", "auto"), 1u);  // an adjacent swap is one edit
}

}  // namespace
}  // namespace haven::core
