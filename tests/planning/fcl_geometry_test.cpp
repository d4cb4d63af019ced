// The exact box-sweep interval (separating axes) against FCL's discrete test at dense samples.
#include "../../planning/src/fcl_geometry.hpp"

#include "binpick/core/rng.hpp"

#include <gtest/gtest.h>

namespace binpick::planning {
namespace {

OrientedBox random_box(Rng& rng, double spread) {
  OrientedBox b;
  const Eigen::Quaterniond q(standard_normal(rng), standard_normal(rng), standard_normal(rng), standard_normal(rng));
  b.X_AB.linear() = q.normalized().toRotationMatrix();
  b.X_AB.translation() = spread * Eigen::Vector3d(uniform01(rng) - 0.5, uniform01(rng) - 0.5, uniform01(rng) - 0.5);
  b.half_extents = Eigen::Vector3d(0.001 + 0.05 * uniform01(rng), 0.001 + 0.05 * uniform01(rng), 0.001 + 0.05 * uniform01(rng));
  return b;
}

TEST(BoxSweepInterval, AgreesWithFclAtDenseSamples) {
  Rng rng = make_rng(3, 0, "sweep_test");
  int hits = 0, misses = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const OrientedBox moving = random_box(rng, 0.3);
    const OrientedBox fixed = random_box(rng, 0.1);
    const Eigen::Vector3d d = -moving.X_AB.translation() * 2.0;  // passes near the origin
    const auto interval = box_sweep_interval(moving, d, fixed);
    const int n = 1000;
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      OrientedBox m = moving;
      m.X_AB.translation() += t * d;
      const bool fcl_hit = fcl_boxes_collide(m, fixed);
      // Away from the interval's ends by one sample, the two must agree.
      const double margin = 1.5 / n;
      if (interval && t > interval->first + margin && t < interval->second - margin) {
        EXPECT_TRUE(fcl_hit) << trial << " t " << t;
      } else if (!interval || t < interval->first - margin || t > interval->second + margin) {
        EXPECT_FALSE(fcl_hit) << trial << " t " << t;
      }
    }
    (interval ? hits : misses) += 1;
  }
  // The random set must exercise both outcomes.
  EXPECT_GT(hits, 30);
  EXPECT_GT(misses, 20);
}

TEST(BoxSweepInterval, HeadOnContactTimes) {
  OrientedBox moving;
  moving.half_extents = Eigen::Vector3d(0.01, 0.01, 0.01);
  moving.X_AB.translation() = Eigen::Vector3d(0, 0, 1.0);
  OrientedBox fixed;
  fixed.half_extents = Eigen::Vector3d(0.1, 0.1, 0.001);  // 2 mm plate at z = 0.5
  const auto interval = box_sweep_interval(moving, Eigen::Vector3d(0, 0, -1.0), fixed);
  ASSERT_TRUE(interval.has_value());
  fixed.X_AB.translation() = Eigen::Vector3d(0, 0, 0.5);
  const auto i2 = box_sweep_interval(moving, Eigen::Vector3d(0, 0, -1.0), fixed);
  ASSERT_TRUE(i2.has_value());
  EXPECT_NEAR(i2->first, 0.5 - 0.011, 1e-12);
  EXPECT_NEAR(i2->second, 0.5 + 0.011, 1e-12);
  fixed.X_AB.translation() = Eigen::Vector3d(0.111, 0, 0.5);  // 1 mm beside the path
  EXPECT_FALSE(box_sweep_interval(moving, Eigen::Vector3d(0, 0, -1.0), fixed).has_value());
}

}  // namespace
}  // namespace binpick::planning
