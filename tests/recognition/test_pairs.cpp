// Model feature pairs, rotation helpers and symmetry folding.
#include "../../recognition/src/pairs.hpp"

#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

TEST(MakeFeaturePairs, BoxHasThirtyOrderedPairsWithRightAngles) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  const auto pairs = make_feature_pairs(box);
  ASSERT_EQ(pairs.size(), 30u);
  int right = 0, opposite = 0;
  for (const auto& p : pairs) {
    if (std::abs(p.angle - M_PI / 2) < 1e-9) ++right;
    if (std::abs(p.angle - M_PI) < 1e-9) ++opposite;
  }
  EXPECT_EQ(right, 24);
  EXPECT_EQ(opposite, 6);
}

TEST(MakeFeaturePairs, IgnoredFeaturesAreLeftOut) {
  ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  box.planes[1].ignore = true;  // the base plane, as the paper does
  EXPECT_EQ(make_feature_pairs(box).size(), 20u);
  EXPECT_EQ(usable_feature_count(box), 5);
}

TEST(RotationFromDirections, RecoversAKnownRotation) {
  Rng rng(7);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Matrix3d R = random_rotation(rng);
    const Eigen::Vector3d a = Eigen::Vector3d(0.3, -0.2, 0.9).normalized(), b = Eigen::Vector3d(-0.5, 0.8, 0.1).normalized();
    const Eigen::Matrix3d R_est = rotation_from_directions(a, b, R * a, R * b);
    EXPECT_LT(rotation_angle(R, R_est), 1e-6);
  }
}

TEST(FoldSymmetry, SymmetricRotationsShareOneRepresentative) {
  const ObjectModel cube = make_cube_model(0.02);
  ASSERT_EQ(cube.symmetries.size(), 24u);
  Rng rng(3);
  const Eigen::Matrix3d R = random_rotation(rng);
  const Eigen::Matrix3d canonical = fold_symmetry(R, cube.symmetries);
  for (const auto& S : cube.symmetries) EXPECT_LT(rotation_angle(fold_symmetry(R * S, cube.symmetries), canonical), 1e-6);
  // The canonical one is the closest to the identity of the orbit.
  for (const auto& S : cube.symmetries)
    EXPECT_LE(rotation_angle(Eigen::Matrix3d::Identity(), canonical), rotation_angle(Eigen::Matrix3d::Identity(), R * S) + 1e-12);
  EXPECT_LT(symmetric_rotation_angle(R, R * cube.symmetries[5], cube.symmetries), 1e-6);
}

}  // namespace
// The bound answers as the angle itself does, also for rotations a hair either side of it (where
// the arccosine decides) and for symmetric models; closest_symmetry() is the angle's own index.
TEST(RotationAngleBound, AnswersAsTheAngleDoes) {
  const ObjectModel box = testing::make_box_model({0.05, 0.03, 0.02}, true);
  const std::vector<Eigen::Matrix3d> none;
  int mismatches = 0, near_bound = 0;
  for (int k = 0; k < 2000; ++k) {
    const double bound = 0.05 + 0.001 * (k % 500);
    const RotationAngleBound b(bound);
    const Eigen::Matrix3d A = testing::rot(Eigen::Vector3d(std::sin(k), std::cos(3.0 * k), 0.5 + 0.1 * (k % 7)), 0.01 * k);
    // Offsets around the bound: well inside, a few ulps either side, exactly on it, well beyond.
    const double offsets[] = {-0.02, -1e-12, -1e-15, 0.0, 1e-15, 1e-12, 0.02};
    const double d = offsets[k % 7];
    const Eigen::Matrix3d B = A * testing::rot(Eigen::Vector3d(std::cos(k), 0.3, std::sin(2.0 * k)), bound + d);
    for (const auto* syms : {&none, &box.symmetries}) {
      int best = -1;
      const double angle = symmetric_rotation_angle(A, B, *syms, &best);
      near_bound += std::abs(angle - bound) < 1e-9 ? 1 : 0;
      mismatches += (b.at_most(A, B, *syms) != (angle <= bound)) + (b.below(A, B, *syms) != (angle < bound)) +
                    (closest_symmetry(A, B, *syms) != best);
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(near_bound, 500);  // the close cases were exercised
}

}  // namespace binpick::recognition
