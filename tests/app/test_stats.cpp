#include "binpick/app/stats.hpp"

#include <gtest/gtest.h>

namespace binpick::app {
namespace {

TEST(StatsTest, WilsonMatchesReferenceValues) {
  // 8 of 10 at 95 %: Wilson interval [0.4902, 0.9433] (standard published example values).
  const Interval i = wilson_interval(8, 10);
  EXPECT_NEAR(i.estimate, 0.8, 1e-12);
  EXPECT_NEAR(i.low, 0.4902, 1e-4);
  EXPECT_NEAR(i.high, 0.9433, 1e-4);
  const Interval all = wilson_interval(20, 20);
  EXPECT_NEAR(all.high, 1.0, 1e-12);
  EXPECT_NEAR(all.low, 0.8389, 1e-4);
  const Interval none = wilson_interval(0, 0);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_EQ(none.high, 1.0);
}

TEST(StatsTest, Median) {
  EXPECT_EQ(median({}), 0.0);
  EXPECT_EQ(median({3, 1, 2}), 2.0);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
}

}  // namespace
}  // namespace binpick::app
