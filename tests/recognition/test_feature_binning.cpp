// Feature extraction on the 2×2-binned cloud (features.cpp): labels, counts and plane measures are
// given back at full resolution, and narrow faces survive the binning.
#include "binpick/recognition/features.hpp"

#include "../../recognition/src/features_detail.hpp"
#include "test_features_raycast.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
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

constexpr double kBinningDeg = std::numbers::pi / 180.0;

TEST(FeaturesBinning, FullResolutionLabelsLieOnTheirSurfaceAndAreCounted) {
  const CameraIntrinsics K;
  const RecognitionParams params;
  RaycastScene scene;
  const Eigen::Matrix3d R = rot(Vector3d(1, 1, 0).normalized(), 35.0 * kBinningDeg);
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
  for (std::size_t c = 0; c < f.cylinders.size(); ++c) EXPECT_EQ(f.cylinders[c].pixel_count, count[f.planes.size() + c]);
  // The floor and the three faces cover almost every pixel: binning loses only edge pixels.
  EXPECT_GT(labelled, static_cast<int>(0.97 * K.width * K.height));
}

TEST(FeaturesBinning, NarrowFaceKeepsItsWidth) {
  // 80 × 12 mm at 0.9 m, tilted 25°: about 12 pixels, 6 cells across.
  const CameraIntrinsics K;
  const RecognitionParams params;
  const Eigen::Matrix3d R = rot(Vector3d::UnitY(), 25.0 * kBinningDeg) * rot(Vector3d::UnitZ(), 10.0 * kBinningDeg);
  const Vector3d center(0.01, 0.015, 0.9);
  RaycastScene scene;
  scene.rects.push_back(RectPatch{center, R.col(0), R.col(1), 0.04, 0.006});
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.planes.size(), 1u);
  const ScenePlane& p = f.planes[0];
  const double footprint = 0.9 / 1000.0 / std::cos(25.0 * kBinningDeg);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(p.normal_C.dot(R.col(2))))), 0.5 * kBinningDeg);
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
  const Eigen::Matrix3d R = rot(Vector3d::UnitX(), 15.0 * kBinningDeg);
  RaycastScene scene;
  scene.planes.push_back(InfinitePlane{R * Vector3d(0, 0, -1), -R.col(2).dot(Vector3d(0, 0, 0.8))});
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.region.size(), static_cast<std::size_t>(K.width) * K.height);
  ASSERT_EQ(f.planes.size(), 1u);
  EXPECT_LT(std::acos(std::min(1.0, std::abs(f.planes[0].normal_C.dot(R.col(2))))), 0.2 * kBinningDeg);
  for (int v = 0; v < K.height; ++v) EXPECT_EQ(f.region[static_cast<std::size_t>(v) * K.width + K.width - 1], -1);
  for (int u = 0; u < K.width; ++u) EXPECT_EQ(f.region[static_cast<std::size_t>(K.height - 1) * K.width + u], -1);
  EXPECT_GT(f.planes[0].pixel_count, static_cast<int>(0.95 * 200 * 150));
}

// The binning rule written out plainly over full-resolution normals from compute_normals(): a cell
// averages the valid pixels within one pixel's depth jump of its nearest one, and their normals
// when those agree.
void reference_binning(const detail::Cloud& full, const CameraIntrinsics& K, std::vector<Eigen::Vector3f>& points,
                       std::vector<Eigen::Vector3f>& normals) {
  const int W = full.width / 2, H = full.height / 2;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float ifx = static_cast<float>(1.0 / K.fx);
  points.assign(static_cast<std::size_t>(W) * H, Eigen::Vector3f(nan, nan, nan));
  normals.assign(static_cast<std::size_t>(W) * H, Eigen::Vector3f(nan, nan, nan));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      int idx[4];
      float zmin = std::numeric_limits<float>::infinity();
      for (int k = 0; k < 4; ++k) {
        idx[k] = (2 * v + k / 2) * full.width + 2 * u + k % 2;
        if (full.points[idx[k]].z() < zmin) zmin = full.points[idx[k]].z();
      }
      if (!std::isfinite(zmin)) continue;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero(), nsum = Eigen::Vector3f::Zero();
      int n = 0, nn = 0;
      for (const int i : idx) {
        if (!(full.points[i].z() - zmin < detail::jump_tolerance(zmin, ifx, 1))) continue;
        sum += full.points[i];
        ++n;
        if (std::isfinite(full.normals[i].z())) {
          nsum += full.normals[i];
          ++nn;
        }
      }
      const std::size_t c = static_cast<std::size_t>(v) * W + u;
      points[c] = sum / static_cast<float>(n);
      if (nn > 0 && nsum.norm() > 0.9f * static_cast<float>(nn)) normals[c] = nsum / nsum.norm();
    }
}

bool same_or_both_nan(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  for (int k = 0; k < 3; ++k)
    if (!(a(k) == b(k) || (std::isnan(a(k)) && std::isnan(b(k))))) return false;
  return true;
}

TEST(FeaturesBinning, StreamedBinnedNormalsEqualBinningTheFullResolutionNormals) {
  // A noisy box on the floor with a hole: jumps, one-sided tangents at the border and at the hole,
  // cells across the silhouette. The streamed binning (two rows of normals at a time) must give
  // exactly what binning the stored full-resolution normals gives.
  const CameraIntrinsics K;
  RaycastScene scene;
  scene.boxes.push_back(
      Box{rot(Vector3d(1, -1, 0.5).normalized(), 40.0 * kBinningDeg), Vector3d(-0.03, 0.02, 0.93), Vector3d(0.035, 0.02, 0.015)});
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  Rng rng = make_rng(7, 0, "binned-normals-test");
  DepthImage depth = render(scene, K, 0.0005, &rng);
  for (int v = 300; v < 330; ++v)
    for (int u = 400; u < 460; ++u) depth.depth[static_cast<std::size_t>(v) * K.width + u] = 0.0f;
  for (const int h : {1, 3}) {
    detail::Cloud full, binned;
    detail::back_project(depth, K, full);
    detail::compute_normals(full, K, h);
    detail::compute_binned_normals(full, K, h, binned);
    std::vector<Eigen::Vector3f> points, normals;
    reference_binning(full, K, points, normals);
    ASSERT_EQ(binned.width, K.width / 2);
    ASSERT_EQ(binned.height, K.height / 2);
    int with_normal = 0, mismatches = 0;
    for (std::size_t c = 0; c < points.size(); ++c) {
      mismatches += !same_or_both_nan(binned.points[c], points[c]) || !same_or_both_nan(binned.normals[c], normals[c]);
      with_normal += std::isfinite(normals[c].z());
    }
    EXPECT_EQ(mismatches, 0) << "half_window " << h;
    // Most cells have a normal; the hole and the jumps leave some without.
    EXPECT_GT(with_normal, static_cast<int>(0.9 * points.size())) << "half_window " << h;
    EXPECT_LT(with_normal, static_cast<int>(points.size())) << "half_window " << h;
    // Known answer: a floor cell far from the box sees the floor's normal (0, 0, -1).
    const Eigen::Vector3f& floor = binned.normals[static_cast<std::size_t>(20) * binned.width + 20];
    EXPECT_NEAR(floor.z(), -1.0f, 0.01f) << "half_window " << h;  // within ~8° at 0.5 mm noise
  }
}

}  // namespace
}  // namespace binpick::recognition
