// samples_for_search: for every pose a local search can reach, the reduced sample set gives
// depth_support's counts exactly; and it is materially smaller than the whole set.
#include "../../recognition/src/search_samples.hpp"

#include "binpick/core/model_io.hpp"
#include "binpick/core/rng.hpp"

#include "../../recognition/src/simd_level.hpp"
#include "test_features_raycast.hpp"
#include "test_paths.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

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

// The vector builds of the test (AVX2, AVX-512, as the CPU offers) keep exactly the samples the
// portable loop keeps, on the casting's samples (and odd-length prefixes of them) under poses,
// centres and moves of every size, the limit cases included.
TEST(SamplesForSearch, VectorBuildsKeepTheSamplesThePortableLoopKeeps) {
  const detail::SimdLevel offered = detail::simd_level();
  if (offered == detail::SimdLevel::kSse2) GTEST_SKIP() << "this CPU (or BINPICK_SIMD) offers no vector build above SSE2";
  const ObjectModel casting = load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models" / "casting" / "casting.yaml");
  std::vector<SurfaceSamples> sets = {sample_surface(casting, 0.004), sample_surface(casting, 0.008)};
  for (const std::size_t n : {1, 7, 9, 13, 100}) {
    SurfaceSamples prefix;
    prefix.p_O.assign(sets[1].p_O.begin(), sets[1].p_O.begin() + static_cast<std::ptrdiff_t>(n));
    prefix.n_O.assign(sets[1].n_O.begin(), sets[1].n_O.begin() + static_cast<std::ptrdiff_t>(n));
    group_samples(prefix);
    sets.push_back(prefix);
  }
  Rng rng(41);
  long long mismatches = 0, compared = 0, kept = 0, total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Pose X = testing::make_pose(testing::rot(random_unit(rng), M_PI * uniform01(rng)),
                                      {0.2 * standard_normal(rng), 0.2 * standard_normal(rng), 0.9 + 0.1 * standard_normal(rng)});
    const Eigen::Vector3d centre =
        trial % 2 ? Eigen::Vector3d(X.translation() + 0.02 * random_unit(rng)) : Eigen::Vector3d::Zero();
    const double max_turn = trial % 3 == 0 ? 0.0 : 0.3 * uniform01(rng);
    const double max_shift = trial % 7 == 0 ? 1.0 : 0.05 * uniform01(rng);  // some larger than the distance
    for (const SurfaceSamples& s : sets) {
      SurfaceSamples want;
      {
        detail::ScopedSimdCap portable(detail::SimdLevel::kSse2);
        want = samples_for_search(s, X, centre, max_turn, max_shift);
      }
      for (const detail::SimdLevel level : {detail::SimdLevel::kAvx2, detail::SimdLevel::kAvx512}) {
        if (static_cast<int>(level) > static_cast<int>(offered)) continue;
        detail::ScopedSimdCap cap(level);
        const SurfaceSamples got = samples_for_search(s, X, centre, max_turn, max_shift);
        mismatches +=
            got.p_O != want.p_O || got.n_O != want.n_O || got.groups.size() != want.groups.size() || got.columns != want.columns;
        ++compared;
      }
      kept += static_cast<long long>(want.p_O.size());
      total += static_cast<long long>(s.p_O.size());
    }
  }
  EXPECT_EQ(mismatches, 0) << "of " << compared << " comparisons";
  EXPECT_GT(kept, total / 4);  // both outcomes occur
  EXPECT_LT(kept, total * 3 / 4 + total / 8);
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
