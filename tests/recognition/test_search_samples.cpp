// samples_for_search: for every pose a local search can reach, the reduced sample set gives
// depth_support's counts exactly; and it is materially smaller than the whole set.
#include "binpick/recognition/search_samples.hpp"

#include "binpick/core/rng.hpp"

#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace binpick::recognition {
namespace {

Eigen::Vector3d random_unit(Rng& rng) {
  return Eigen::Vector3d(standard_normal(rng), standard_normal(rng), standard_normal(rng)).normalized();
}

TEST(SamplesForSearch, EveryReachablePoseCountsTheSameAsWithAllSamples) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const SurfaceSamples all = sample_surface(box, 0.004);
  const CameraIntrinsics K;
  Rng rng(11);
  std::size_t kept = 0, total = 0;
  int poses = 0, mismatches = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const Eigen::Matrix3d R = testing::rot(random_unit(rng), M_PI * uniform01(rng));
    const Eigen::Vector3d t(0.15 * standard_normal(rng), 0.1 * standard_normal(rng), 0.9 + 0.05 * standard_normal(rng));
    test::RaycastScene scene;
    scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
    scene.boxes.push_back({R, t, half});
    const DepthImage depth = test::render(scene, K);
    const Pose X = testing::make_pose(R, t);
    // The two searches of recognize(): a face turned about its centre and shifted, and a line.
    const bool face = trial % 2 == 0;
    const Eigen::Vector3d centre = face ? Eigen::Vector3d(t + R * Eigen::Vector3d(0.0, 0.0, half.z())) : Eigen::Vector3d::Zero();
    const double max_turn = face ? 0.19 : 0.0, max_shift = face ? 0.0043 : 0.07;
    const SurfaceSamples some = samples_for_search(all, X, centre, max_turn, max_shift);
    kept += some.p_O.size();
    total += all.p_O.size();
    for (int k = 0; k < 20; ++k) {
      // Moves at the bound as well as inside it.
      const double a = (k % 4 == 0 ? 1.0 : uniform01(rng)) * max_turn;
      const double s = (k % 4 == 0 ? 1.0 : uniform01(rng)) * max_shift;
      const Eigen::Matrix3d turn = testing::rot(random_unit(rng), a);
      Pose Y = X;
      Y.linear() = turn * R;
      Y.translation() = centre + turn * (t - centre) + s * random_unit(rng);
      const DepthSupport want = depth_support(all, Y, depth, K, 0.004, 0.005, true);
      const DepthSupport got = depth_support(some, Y, depth, K, 0.004, 0.005, true);
      ++poses;
      mismatches += want.facing != got.facing || want.measured != got.measured || want.inliers != got.inliers ||
                    want.through != got.through || want.inlier_pixels != got.inlier_pixels;
    }
  }
  EXPECT_EQ(poses, 3000);
  EXPECT_EQ(mismatches, 0);
  // About half of a box faces away; a search this small must not keep much more.
  EXPECT_LT(static_cast<double>(kept), 0.75 * static_cast<double>(total));
  EXPECT_GT(static_cast<double>(kept), 0.3 * static_cast<double>(total));
}

TEST(SamplesForSearch, AMoveLargerThanTheDistanceKeepsEverySample) {
  const ObjectModel box = testing::make_box_model(Eigen::Vector3d(0.05, 0.03, 0.02), true);
  const SurfaceSamples all = sample_surface(box, 0.008);
  const Pose X = testing::make_pose(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.5});
  EXPECT_EQ(samples_for_search(all, X, Eigen::Vector3d::Zero(), 0.0, 1.0).p_O.size(), all.p_O.size());
  EXPECT_EQ(samples_for_search(all, X, Eigen::Vector3d::Zero(), 2.0, 0.0).p_O.size(), all.p_O.size());
}

}  // namespace
}  // namespace binpick::recognition
