#include "binpick/core/geometry.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/core/hash.hpp"
#include "binpick/core/rng.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <set>

namespace binpick {
namespace {

TEST(GeometryTest, RpyComposesExtrinsicXYZ) {
  const Pose X = pose_from_xyz_rpy({1, 2, 3}, {0, 0, M_PI / 2});
  EXPECT_TRUE((X * Eigen::Vector3d::UnitX() - Eigen::Vector3d(1, 3, 3)).norm() < 1e-12);
  EXPECT_TRUE(is_valid_pose(X));
}

TEST(GeometryTest, InvalidPoseIsRejected) {
  Pose X = Pose::Identity();
  X.linear() *= 2.0;
  EXPECT_FALSE(is_valid_pose(X));
  X = Pose::Identity();
  X.translation().x() = std::nan("");
  EXPECT_FALSE(is_valid_pose(X));
}

TEST(GeometryTest, OrientedBoxContains) {
  OrientedBox box{pose_from_xyz_rpy({0, 0, 1}, {0, 0, M_PI / 4}), {0.1, 0.2, 0.3}};
  EXPECT_TRUE(box.contains({0, 0, 1}));
  EXPECT_FALSE(box.contains({0.2, 0.0, 1}));  // beyond the rotated x half extent
  EXPECT_NEAR(box.volume(), 8 * 0.006, 1e-12);
}

TEST(GeometryTest, RotationAngleAndOrthogonal) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(rotation_angle_between(Eigen::Matrix3d::Identity(), R), 0.3, 1e-12);
  for (const Eigen::Vector3d& n : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.2, 0.3, -5)}) {
    EXPECT_NEAR(any_orthogonal(n).dot(n), 0.0, 1e-12);
    EXPECT_NEAR(any_orthogonal(n).norm(), 1.0, 1e-12);
  }
}

TEST(GripperTest, FingersStraddleTheOpening) {
  const GripperModel g;
  const auto boxes = gripper_boxes_G(g, 0.08);
  ASSERT_EQ(boxes.size(), 3u);
  // Inner faces of the fingers are exactly the opening apart, palm above (−z) the fingers.
  const double inner_a = boxes[1].X_AB.translation().y() + boxes[1].half_extents.y();
  const double inner_b = boxes[2].X_AB.translation().y() - boxes[2].half_extents.y();
  EXPECT_NEAR(inner_b - inner_a, 0.08, 1e-12);
  EXPECT_LT(boxes[0].X_AB.translation().z(), boxes[1].X_AB.translation().z());
}

TEST(RngTest, StreamsAreStableAndIndependent) {
  EXPECT_EQ(derive_seed(1, 0, "drop"), derive_seed(1, 0, "drop"));
  std::set<std::uint64_t> seeds{derive_seed(1, 0, "drop"), derive_seed(1, 1, "drop"), derive_seed(2, 0, "drop"),
                                derive_seed(1, 0, "sensor")};
  EXPECT_EQ(seeds.size(), 4u);
  Rng a = make_rng(5, 3, "x"), b = make_rng(5, 3, "x");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a(), b());
}

TEST(HashTest, Fnv1aMatchesThePublishedVectorsAndChains) {
  EXPECT_EQ(fnv1a("", 0), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a("a", 1), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a("foobar", 6), 0x85944171f73967e8ULL);
  EXPECT_EQ(fnv1a("bar", 3, fnv1a("foo", 3)), fnv1a("foobar", 6));
}

TEST(HashTest, HashWordsSeesEveryByteAndTheTail) {
  const char text[] = "0123456789abcdefXYZ";  // two words and a three-byte tail
  const std::uint64_t h = hash_words(text, 19);
  EXPECT_EQ(h, hash_words(text, 19));
  for (std::size_t i = 0; i < 19; ++i) {
    char changed[20];
    std::memcpy(changed, text, sizeof(changed));
    changed[i] ^= 1;
    EXPECT_NE(hash_words(changed, 19), h) << "byte " << i;
  }
  EXPECT_NE(hash_words(text, 18), h);
  EXPECT_EQ(hash_words(text, 0), kFnv1aOffset);
}

// Seeds are part of every log: a change here changes every result of every run.
TEST(RngTest, DerivedSeedsAreTheDocumentedSplitMixOfTheFnv1aStreamName) {
  EXPECT_EQ(derive_seed(1, 0, "drop"), 0xfa2afaac3b636f0cULL);
}

TEST(RngTest, UniformAndNormalMoments) {
  Rng rng = make_rng(42, 0, "moments");
  double s = 0, s2 = 0, u = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double z = standard_normal(rng);
    s += z;
    s2 += z * z;
    const double x = uniform01(rng);
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    u += x;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(u / n, 0.5, 0.005);
}

}  // namespace
}  // namespace binpick
