// Feature extraction on the 2×2-binned cloud (features.cpp): labels, counts and plane measures are
// given back at full resolution, and narrow faces survive the binning.
#include "binpick/recognition/features.hpp"

#include "test_features_raycast.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace binpick::recognition {
namespace {

using binpick::test::Box;
using binpick::test::InfinitePlane;
using binpick::test::RaycastScene;
using binpick::test::RectPatch;
using binpick::test::render;
using binpick::test::rot;
using Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(FeaturesBinning, FullResolutionLabelsLieOnTheirSurfaceAndAreCounted) {
  const CameraIntrinsics K;
  const RecognitionParams params;
  RaycastScene scene;
  const Eigen::Matrix3d R = rot(Vector3d(1, 1, 0).normalized(), 35.0 * kDeg);
  scene.boxes.push_back(Box{R, Vector3d(0.02, -0.01, 0.94), Vector3d(0.03, 0.025, 0.02)});
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  const DepthImage depth = render(scene, K);
  const SceneFeatures f = extract_features(depth, K, params);
  ASSERT_GE(f.planes.size(), 3u);
  ASSERT_EQ(f.region.size(), depth.depth.size());
  std::vector<int> count(f.planes.size() + f.cylinders.size(), 0);
  int labelled = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const int id = f.region[static_cast<std::size_t>(v) * K.width + u];
      if (id < 0) continue;
      ASSERT_LT(id, static_cast<int>(count.size()));
      ++count[id];
      ++labelled;
      if (id >= static_cast<int>(f.planes.size())) continue;
      // A cell on the box's silhouette also holds floor pixels: they must not take the face's label.
      const double z = depth.depth[static_cast<std::size_t>(v) * K.width + u];
      const Vector3d p = K.back_project(u, v, z);
      EXPECT_LT(std::abs(f.planes[id].normal_C.dot(p) - f.planes[id].offset), params.plane_distance_tol);
    }
  }
  for (std::size_t p = 0; p < f.planes.size(); ++p) EXPECT_EQ(f.planes[p].pixel_count, count[p]);
  for (std::size_t c = 0; c < f.cylinders.size(); ++c)
    EXPECT_EQ(f.cylinders[c].pixel_count, count[f.planes.size() + c]);
  // The floor and the three faces cover almost every pixel: binning loses only edge pixels.
  EXPECT_GT(labelled, static_cast<int>(0.97 * K.width * K.height));
}

TEST(FeaturesBinning, NarrowFaceKeepsItsWidth) {
  // 80 × 12 mm at 0.9 m, tilted 25°: about 12 pixels, 6 cells across.
  const CameraIntrinsics K;
  const RecognitionParams params;
  const Eigen::Matrix3d R = rot(Vector3d::UnitY(), 25.0 * kDeg) * rot(Vector3d::UnitZ(), 10.0 * kDeg);
  const Vector3d center(0.01, 0.015, 0.9);
  RaycastScene scene;
  scene.rects.push_back(RectPatch{center, R.col(0), R.col(1), 0.04, 0.006});
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.planes.size(), 1u);
  const ScenePlane& p = f.planes[0];
  const double footprint = 0.9 / 1000.0 / std::cos(25.0 * kDeg);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(p.normal_C.dot(R.col(2))))), 0.5 * kDeg);
  EXPECT_NEAR(p.rect_half_u, 0.04, 1.5 * footprint);
  EXPECT_NEAR(p.rect_half_v, 0.006, 1.5 * footprint);
  EXPECT_NEAR(p.area, 0.08 * 0.012, 0.1 * 0.08 * 0.012);
  EXPECT_LT((p.rect_center_C - center).norm(), 1.5 * footprint);
}

TEST(FeaturesBinning, OddImageSizeKeepsTheLastRowAndColumnUnlabelled) {
  // 201 × 151: the binned cloud is 100 × 75 cells, and the pixels outside the cells stay -1.
  CameraIntrinsics K;
  K.width = 201;
  K.height = 151;
  K.fx = K.fy = 300.0;
  K.cx = 100.0;
  K.cy = 75.0;
  const RecognitionParams params;
  const Eigen::Matrix3d R = rot(Vector3d::UnitX(), 15.0 * kDeg);
  RaycastScene scene;
  scene.planes.push_back(InfinitePlane{R * Vector3d(0, 0, -1), -R.col(2).dot(Vector3d(0, 0, 0.8))});
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.region.size(), static_cast<std::size_t>(K.width) * K.height);
  ASSERT_EQ(f.planes.size(), 1u);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(f.planes[0].normal_C.dot(R.col(2))))), 0.2 * kDeg);
  for (int v = 0; v < K.height; ++v) EXPECT_EQ(f.region[static_cast<std::size_t>(v) * K.width + K.width - 1], -1);
  for (int u = 0; u < K.width; ++u) EXPECT_EQ(f.region[static_cast<std::size_t>(K.height - 1) * K.width + u], -1);
  EXPECT_GT(f.planes[0].pixel_count, static_cast<int>(0.95 * 200 * 150));
}

}  // namespace
}  // namespace binpick::recognition
