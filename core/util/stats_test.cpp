#include "core/util/stats.h"

#include <gtest/gtest.h>

namespace host3r::core {
namespace {

TEST(Stats, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(median({3.0}), 3.0);
  EXPECT_EQ(median({5.0, 1.0, 3.0}), 3.0);
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_EQ(median({-1.0, 7.0}), 3.0);
}

TEST(Stats, UpperMedianTakesTheElementAtHalfTheCount) {
  EXPECT_EQ(upper_median({3.0}), 3.0);
  EXPECT_EQ(upper_median({5.0, 1.0, 3.0}), 3.0);
  EXPECT_EQ(upper_median({4.0, 1.0, 3.0, 2.0}), 3.0);
}

TEST(Stats, EmptySampleIsRefused) {
  EXPECT_DEATH(median({}), "median of an empty sample");
  EXPECT_DEATH(upper_median({}), "median of an empty sample");
}

}  // namespace
}  // namespace host3r::core
