// Feature extraction on analytically ray-cast depth images whose planes and cylinders are known.
#include "binpick/recognition/features.hpp"

#include "binpick/core/error.hpp"
#include "test_features_raycast.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace binpick::recognition {
namespace {

using binpick::test::Box;
using binpick::test::Cylinder;
using binpick::test::InfinitePlane;
using binpick::test::RaycastScene;
using binpick::test::RectPatch;
using binpick::test::render;
using binpick::test::rot;
using Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;

double angle_between(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}
// Angle between lines (sign-free).
double line_angle(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0));
}

// The plane whose normal is closest to `n` (index, or -1 when there is none within `tol`).
int find_plane(const SceneFeatures& f, const Vector3d& n, double tol) {
  int best = -1;
  double best_angle = tol;
  for (std::size_t i = 0; i < f.planes.size(); ++i) {
    const double a = angle_between(f.planes[i].normal_C, n);
    if (a < best_angle) {
      best_angle = a;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// A rectangle seen by the camera, normal pointing towards it.
RectPatch tilted_rect(const Vector3d& center, const Eigen::Matrix3d& R, double half_u, double half_v) {
  return RectPatch{center, R.col(0), R.col(1), half_u, half_v};
}

Vector3d facing(const Vector3d& n, const Vector3d& at) { return n.dot(at) < 0.0 ? n : -n; }

class FeaturesTest : public ::testing::Test {
 protected:
  CameraIntrinsics K;  // 640×480, fx = fy = 1000
  RecognitionParams params;
};

TEST_F(FeaturesTest, SinglePlaneAtKnownPose) {
  const Eigen::Matrix3d R = rot(Vector3d(1.0, 0.5, 0.0), 25.0 * kDeg) * rot(Vector3d::UnitZ(), 10.0 * kDeg);
  const Vector3d center(0.02, -0.01, 1.0);
  RaycastScene scene;
  scene.rects.push_back(tilted_rect(center, R, 0.10, 0.075));
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.planes.size(), 1u);
  EXPECT_TRUE(f.cylinders.empty());
  const ScenePlane& p = f.planes[0];
  const Vector3d n_true = facing(R.col(2), center);
  EXPECT_LT(angle_between(p.normal_C, n_true), 0.5 * kDeg);
  EXPECT_NEAR(p.offset, n_true.dot(center), 0.0005);
  EXPECT_LT(p.normal_C.dot(p.centroid_C), 0.0);  // faces the camera
  EXPECT_NEAR(p.area, 0.2 * 0.15, 0.05 * 0.2 * 0.15);
  EXPECT_LT(p.rms, 1e-5);
  EXPECT_GT(f.normals_ms, 0.0);
  EXPECT_GT(f.regions_ms, 0.0);
  ASSERT_EQ(f.region.size(), static_cast<std::size_t>(K.width * K.height));
  EXPECT_EQ(f.region[240 * 640 + 320], 0);
  EXPECT_EQ(f.region[0], -1);
}

TEST_F(FeaturesTest, CoveringRectangleMatchesPatch) {
  // 120 × 60 mm, in-plane rotation 30°, tilted 20°: footprint ≈ 1 mm per pixel.
  const Eigen::Matrix3d R = rot(Vector3d::UnitX(), 20.0 * kDeg) * rot(Vector3d::UnitZ(), 30.0 * kDeg);
  const Vector3d center(-0.03, 0.02, 0.9);
  RaycastScene scene;
  scene.rects.push_back(tilted_rect(center, R, 0.06, 0.03));
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.planes.size(), 1u);
  const ScenePlane& p = f.planes[0];
  const double footprint = 0.9 / 1000.0 / std::cos(20.0 * kDeg);
  EXPECT_NEAR(p.rect_half_u, 0.06, 1.5 * footprint);
  EXPECT_NEAR(p.rect_half_v, 0.03, 1.5 * footprint);
  EXPECT_LT((p.rect_center_C - center).norm(), 1.5 * footprint);
  EXPECT_LT(line_angle(p.rect_axis_u_C, R.col(0)), 1.0 * kDeg);
  EXPECT_LT(std::abs(p.rect_axis_u_C.dot(p.normal_C)), 1e-9);
  EXPECT_NEAR(p.rect_axis_v_C.norm(), 1.0, 1e-9);
  EXPECT_NEAR(p.area, 0.12 * 0.06, 0.05 * 0.12 * 0.06);
}

// Two faces sharing an edge (a roof), normals `dihedral` apart.
RaycastScene roof(double dihedral, const Vector3d& ridge_mid) {
  const double half = 0.5 * dihedral;
  RaycastScene scene;
  for (const double s : {-1.0, 1.0}) {
    // Face rotated about the ridge (camera y axis); it extends from the ridge along ±u.
    const Eigen::Matrix3d R = rot(Vector3d::UnitY(), s * half);
    const Vector3d u = R.col(0) * s;
    scene.rects.push_back(RectPatch{ridge_mid + u * 0.04, R.col(0), R.col(1), 0.04, 0.05});
  }
  return scene;
}

TEST_F(FeaturesTest, RoofGivesTwoPlanesAtTheDihedralAngle) {
  for (const double dihedral_deg : {15.0, 30.0, 60.0}) {
    SCOPED_TRACE(dihedral_deg);
    const RaycastScene scene = roof(dihedral_deg * kDeg, Vector3d(0.0, 0.0, 0.95));
    const SceneFeatures f = extract_features(render(scene, K), K, params);
    ASSERT_EQ(f.planes.size(), 2u);
    EXPECT_NEAR(angle_between(f.planes[0].normal_C, f.planes[1].normal_C), dihedral_deg * kDeg, 0.3 * kDeg);
    for (const auto& p : f.planes) EXPECT_NEAR(p.area, 0.08 * 0.10, 0.08 * 0.08 * 0.10);
  }
}

Box oblique_box(const Vector3d& center, const Vector3d& half) {
  const Eigen::Matrix3d R = rot(Vector3d(1.0, 1.0, 0.0), 40.0 * kDeg) * rot(Vector3d::UnitZ(), 25.0 * kDeg);
  return Box{R, center, half};
}

TEST_F(FeaturesTest, ObliqueBoxGivesThreePlanes) {
  RaycastScene scene;
  const Box box = oblique_box(Vector3d(0.0, 0.0, 0.9), Vector3d(0.05, 0.04, 0.03));
  scene.boxes.push_back(box);
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.planes.size(), 3u);
  // The three faces towards the camera.
  int matched = 0;
  for (int k = 0; k < 3; ++k) {
    const Vector3d n = facing(box.R_CB.col(k), box.center);
    const Vector3d face_center = box.center + box.half(k) * n;
    const int i = find_plane(f, n, 0.5 * kDeg);
    if (i < 0) continue;
    ++matched;
    SCOPED_TRACE(k);
    EXPECT_NEAR(f.planes[i].offset, n.dot(face_center), 0.0005);
  }
  EXPECT_EQ(matched, 3);
}

TEST_F(FeaturesTest, CylinderPatchGivesAxisAndRadius) {
  RaycastScene scene;
  const Vector3d axis = rot(Vector3d::UnitZ(), 30.0 * kDeg) * rot(Vector3d::UnitY(), 20.0 * kDeg) * Vector3d::UnitX();
  const Cylinder cyl{Vector3d(0.01, 0.0, 0.95), axis.normalized(), 0.02, 0.06};
  scene.cylinders.push_back(cyl);
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});  // floor at z = 1 m
  const SceneFeatures f = extract_features(render(scene, K), K, params);
  ASSERT_EQ(f.cylinders.size(), 1u);
  const SceneCylinder& c = f.cylinders[0];
  EXPECT_LT(line_angle(c.axis_C, cyl.axis), 2.0 * kDeg);
  EXPECT_NEAR(c.radius, 0.02, 0.001);
  // The fitted axis passes through the true one.
  const Vector3d off = c.center_C - cyl.center;
  EXPECT_LT((off - off.dot(cyl.axis) * cyl.axis).norm(), 0.002);
  EXPECT_NEAR(c.half_length, 0.06, 0.006);
  // Floor and the visible cap are planes; no plane is reported on the curved surface.
  EXPECT_GE(find_plane(f, Vector3d(0, 0, -1), 0.5 * kDeg), 0);
  for (const auto& p : f.planes) {
    EXPECT_TRUE(line_angle(p.normal_C, Vector3d::UnitZ()) < 1.0 * kDeg || line_angle(p.normal_C, cyl.axis) < 1.0 * kDeg)
        << p.normal_C.transpose();
  }
  const int cyl_label = static_cast<int>(f.planes.size());
  const Eigen::Vector2d px = K.project(cyl.center - 0.02 * Vector3d::UnitZ());
  EXPECT_EQ(f.region[static_cast<int>(std::lround(px.y())) * K.width + static_cast<int>(std::lround(px.x()))], cyl_label);
}

TEST_F(FeaturesTest, NoisyCylinderStillFits) {
  RaycastScene scene;
  const Cylinder cyl{Vector3d(0.0, 0.0, 0.95), Vector3d(1.0, 0.3, 0.1).normalized(), 0.02, 0.05};
  scene.cylinders.push_back(cyl);
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  Rng rng = make_rng(7, 0, "features-cylinder");
  const SceneFeatures f = extract_features(render(scene, K, 0.0005, &rng), K, params);
  ASSERT_EQ(f.cylinders.size(), 1u);
  EXPECT_LT(line_angle(f.cylinders[0].axis_C, cyl.axis), 2.0 * kDeg);
  EXPECT_NEAR(f.cylinders[0].radius, 0.02, 0.001);
}

// A large patch (thousands of pixels): the start and the trimming rounds run on a subsample, the
// last refinement on every inlier, so radius, axis and RMS must still be those of the whole patch.
TEST_F(FeaturesTest, LargeNoisyCylinderKeepsItsRadiusAndNoise) {
  RaycastScene scene;
  const Cylinder cyl{Vector3d(0.0, 0.01, 0.9), Vector3d(0.9, -0.4, 0.15).normalized(), 0.03, 0.08};
  scene.cylinders.push_back(cyl);
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  Rng rng = make_rng(11, 0, "features-large-cylinder");
  const double sigma = 0.0005;
  const SceneFeatures f = extract_features(render(scene, K, sigma, &rng), K, params);
  ASSERT_EQ(f.cylinders.size(), 1u);
  const SceneCylinder& c = f.cylinders[0];
  EXPECT_GT(c.pixel_count, 5000);
  EXPECT_LT(line_angle(c.axis_C, cyl.axis), 1.0 * kDeg);
  EXPECT_NEAR(c.radius, 0.03, 0.0006);
  EXPECT_NEAR(c.rms, sigma, 0.3 * sigma);  // range noise along the ray, seen across the surface
  const Vector3d off = c.center_C - cyl.center;
  EXPECT_LT((off - off.dot(cyl.axis) * cyl.axis).norm(), 0.001);
}

TEST_F(FeaturesTest, NoiseDoesNotFragmentA50mmFace) {
  RaycastScene scene;
  scene.boxes.push_back(Box{Eigen::Matrix3d::Identity(), Vector3d(0.0, 0.0, 0.975), Vector3d(0.025, 0.025, 0.025)});
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  for (std::uint64_t trial = 0; trial < 3; ++trial) {
    SCOPED_TRACE(trial);
    Rng rng = make_rng(11, trial, "features-noise");
    const SceneFeatures f = extract_features(render(scene, K, 0.0005, &rng), K, params);
    int top = 0;
    for (const auto& p : f.planes) {
      if (std::abs(p.centroid_C.z() - 0.95) < 0.005) {
        ++top;
        EXPECT_LT(angle_between(p.normal_C, Vector3d(0, 0, -1)), 1.0 * kDeg);
        EXPECT_NEAR(p.area, 0.0025, 0.1 * 0.0025);
        EXPECT_NEAR(p.rms, 0.0005, 0.0001);
      }
    }
    EXPECT_EQ(top, 1);
    EXPECT_GE(find_plane(f, Vector3d(0, 0, -1), 1.0 * kDeg), 0);
    EXPECT_EQ(f.planes.size(), 2u);  // top face and floor
    EXPECT_TRUE(f.cylinders.empty());
  }
}

TEST_F(FeaturesTest, NoisyBoxOnTheFloorGivesThreeFacesAndTheFloor) {
  RaycastScene scene;
  const Box box = oblique_box(Vector3d(0.0, 0.0, 0.93), Vector3d(0.05, 0.04, 0.03));
  scene.boxes.push_back(box);
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  Rng rng = make_rng(21, 0, "features-box-noise");
  const SceneFeatures f = extract_features(render(scene, K, 0.0005, &rng), K, params);
  EXPECT_EQ(f.planes.size(), 4u);
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const Vector3d n = facing(box.R_CB.col(k), box.center);
    const int i = find_plane(f, n, 1.5 * kDeg);
    ASSERT_GE(i, 0);
    EXPECT_NEAR(f.planes[i].offset, n.dot(box.center + box.half(k) * n), 0.001);
  }
  EXPECT_GE(find_plane(f, Vector3d(0, 0, -1), 0.2 * kDeg), 0);
  EXPECT_TRUE(f.cylinders.empty());
}

TEST_F(FeaturesTest, BinFloorAmongObjectsIsOnePlane) {
  RaycastScene scene;
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  for (int k = 0; k < 12; ++k) {
    const double x = -0.24 + 0.09 * (k % 6), y = k < 6 ? -0.08 : 0.08;
    scene.boxes.push_back(Box{rot(Vector3d(0.2, 0.1, 1.0), 0.3 * k), Vector3d(x, y, 0.97), Vector3d(0.03, 0.02, 0.03)});
  }
  Rng rng = make_rng(9, 0, "features-bin");
  const SceneFeatures f = extract_features(render(scene, K, 0.0005, &rng), K, params);
  int floors = 0;
  for (const auto& p : f.planes)
    if (std::abs(p.offset + 1.0) < 0.002 && angle_between(p.normal_C, Vector3d(0, 0, -1)) < 0.2 * kDeg) ++floors;
  EXPECT_EQ(floors, 1);
  // Twelve box tops at z = 0.94 m: separate planes, one each.
  int tops = 0;
  for (const auto& p : f.planes)
    if (std::abs(p.centroid_C.z() - 0.94) < 0.003 && p.area > 0.8 * 0.06 * 0.04) ++tops;
  EXPECT_EQ(tops, 12);
}

TEST_F(FeaturesTest, FloorFillingTheImageIsOnePlane) {
  RaycastScene scene;
  const Vector3d n = facing(rot(Vector3d::UnitX(), 5.0 * kDeg) * Vector3d(0, 0, -1), Vector3d(0, 0, 1));
  scene.planes.push_back(InfinitePlane{n, n.dot(Vector3d(0, 0, 1.0))});
  for (const double sigma : {0.0, 0.0005}) {
    SCOPED_TRACE(sigma);
    Rng rng = make_rng(3, 0, "features-floor");
    const SceneFeatures f = extract_features(render(scene, K, sigma, &rng), K, params);
    ASSERT_EQ(f.planes.size(), 1u);
    EXPECT_LT(angle_between(f.planes[0].normal_C, n), 0.1 * kDeg);
    EXPECT_GT(f.planes[0].pixel_count, 0.98 * K.width * K.height);
    // Image footprint at ~1 m: 0.64 × 0.48 m² (slightly more on a tilted plane).
    EXPECT_NEAR(f.planes[0].area, 0.64 * 0.48 / std::cos(5.0 * kDeg), 0.05 * 0.64 * 0.48);
    EXPECT_TRUE(f.cylinders.empty());
  }
}

TEST_F(FeaturesTest, AllNaNGivesNoFeatures) {
  const DepthImage empty(K.width, K.height);
  const SceneFeatures f = extract_features(empty, K, params);
  EXPECT_TRUE(f.planes.empty());
  EXPECT_TRUE(f.cylinders.empty());
  ASSERT_EQ(f.region.size(), static_cast<std::size_t>(K.width * K.height));
  for (int r : f.region) ASSERT_EQ(r, -1);
}

TEST_F(FeaturesTest, NonPositiveDepthsAreHoles) {
  DepthImage img(K.width, K.height);
  for (auto& z : img.depth) z = 0.0f;
  img.at(10, 10) = -1.0f;
  EXPECT_TRUE(extract_features(img, K, params).planes.empty());
}

TEST_F(FeaturesTest, RandomDepthAndTinyImagesDoNotCrash) {
  Rng rng = make_rng(13, 0, "features-garbage");
  DepthImage garbage(K.width, K.height);
  for (auto& z : garbage.depth) z = static_cast<float>(0.5 + uniform01(rng));
  const SceneFeatures f = extract_features(garbage, K, params);
  EXPECT_TRUE(f.planes.empty());
  EXPECT_TRUE(f.cylinders.empty());

  CameraIntrinsics tiny;
  tiny.width = 7;
  tiny.height = 5;
  tiny.cx = 3.0;
  tiny.cy = 2.0;
  DepthImage flat(7, 5);
  for (auto& z : flat.depth) z = 1.0f;
  const SceneFeatures g = extract_features(flat, tiny, params);
  EXPECT_TRUE(g.planes.empty());  // 35 pixels < min_region_pixels
  EXPECT_EQ(g.region.size(), 35u);
}

TEST_F(FeaturesTest, SizeMismatchIsAnInputError) {
  const DepthImage small(320, 240);
  try {
    extract_features(small, K, params);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "depth image is 320x240 but the camera intrinsics are 640x480");
  }
  DepthImage broken(K.width, K.height);
  broken.depth.resize(10);
  try {
    extract_features(broken, K, params);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "depth image 640x480 holds 10 values, expected 307200");
  }
  EXPECT_THROW(estimate_normals(small, K, 3), InputError);
}

TEST_F(FeaturesTest, BadParametersAreInputErrors) {
  const DepthImage img(K.width, K.height);
  RecognitionParams p = params;
  p.plane_distance_tol = 0.0;
  EXPECT_THROW(extract_features(img, K, p), InputError);
  p = params;
  p.normal_radius_px = 0.0;
  EXPECT_THROW(extract_features(img, K, p), InputError);
  EXPECT_THROW(estimate_normals(img, K, 0), InputError);
}

TEST_F(FeaturesTest, DeterministicOnNoisyScene) {
  RaycastScene scene;
  scene.boxes.push_back(oblique_box(Vector3d(0.0, 0.0, 0.9), Vector3d(0.05, 0.04, 0.03)));
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});
  Rng rng = make_rng(5, 0, "features-det");
  const DepthImage img = render(scene, K, 0.0005, &rng);
  const SceneFeatures a = extract_features(img, K, params);
  const SceneFeatures b = extract_features(img, K, params);
  EXPECT_EQ(a.region, b.region);
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    EXPECT_EQ(a.planes[i].normal_C, b.planes[i].normal_C);
    EXPECT_EQ(a.planes[i].area, b.planes[i].area);
  }
}

TEST_F(FeaturesTest, NormalsOfAPlanePointToTheCamera) {
  RaycastScene scene;
  const Eigen::Matrix3d R = rot(Vector3d(0.3, 1.0, 0.0), 35.0 * kDeg);
  const Vector3d center(0.0, 0.0, 1.0);
  scene.rects.push_back(tilted_rect(center, R, 0.1, 0.1));
  const std::vector<Eigen::Vector3f> normals = estimate_normals(render(scene, K), K, 3);
  ASSERT_EQ(normals.size(), static_cast<std::size_t>(K.width * K.height));
  const Vector3d n_true = facing(R.col(2), center);
  const Eigen::Vector3f c = normals[240 * 640 + 320];
  ASSERT_TRUE(c.allFinite());
  EXPECT_LT(angle_between(c.cast<double>(), n_true), 0.05 * kDeg);
  EXPECT_FALSE(normals[0].allFinite());  // no return there
}

TEST_F(FeaturesTest, NormalsAreUndefinedAcrossADepthJumpOnly) {
  // Left half at 0.8 m, right half at 1.0 m: pixels keep one-sided normals up to the jump.
  DepthImage img(K.width, K.height);
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) img.at(u, v) = u < 320 ? 0.8f : 1.0f;
  const std::vector<Eigen::Vector3f> normals = estimate_normals(img, K, 3);
  for (const int u : {316, 319, 320, 323}) {
    const Eigen::Vector3f n = normals[240 * 640 + u];
    ASSERT_TRUE(n.allFinite()) << u;
    EXPECT_LT(angle_between(n.cast<double>(), Vector3d(0, 0, -1)), 0.1 * kDeg) << u;
  }
  const SceneFeatures f = extract_features(img, K, params);
  EXPECT_EQ(f.planes.size(), 2u);
}

}  // namespace
}  // namespace binpick::recognition
