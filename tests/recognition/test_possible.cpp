// Representative positions along a possible object's free line, and the low-peak conflict check.
#include "../../recognition/src/possible.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

TEST(RepresentativePositions, EveryIntervalWithinTheBoundCentred) {
  PositionCluster c;
  c.t_CO = {0.1, 0.0, 0.8};
  c.free_direction_C = Eigen::Vector3d::UnitX();
  c.s_min = -0.025;
  c.s_max = 0.025;
  const auto reps = representative_positions(c, 0.01);
  ASSERT_EQ(reps.size(), 6u);
  EXPECT_NEAR(reps.front().x(), 0.075, 1e-12);
  EXPECT_NEAR(reps.back().x(), 0.125, 1e-12);
  for (std::size_t i = 1; i < reps.size(); ++i) EXPECT_NEAR((reps[i] - reps[i - 1]).norm(), 0.01, 1e-12);
  // Capped: the bound is covered evenly by max_count positions.
  EXPECT_EQ(representative_positions(c, 0.0001, 10).size(), 10u);
  c.determined = true;
  ASSERT_EQ(representative_positions(c, 0.01).size(), 1u);
}

TEST(LowPeakConsistent, TwoThirdsOfTheValidVotesInOneCluster) {
  PositionCluster a, b;
  a.votes = {1, 2};
  b.votes = {3};
  EXPECT_TRUE(low_peak_consistent({a, b}, 3));
  EXPECT_FALSE(low_peak_consistent({b, b, b}, 3));
  EXPECT_FALSE(low_peak_consistent({}, 2));
  EXPECT_TRUE(low_peak_consistent({b}, 1));
}

}  // namespace
}  // namespace binpick::recognition
