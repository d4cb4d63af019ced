// Depth verification: surface samples spread by area, support of a pose against a ray-cast image
// (true pose confirmed, a shifted one seen through), and recognize() keeping one detection per
// object when the image is used to rank and suppress hypotheses.
#include "binpick/recognition/verify.hpp"

#include "binpick/core/error.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"

#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

TEST(SampleSurface, CountFollowsAreaAndNormalsPointOutward) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const double area = 8.0 * (half.x() * half.y() + half.y() * half.z() + half.x() * half.z());
  const SurfaceSamples s = sample_surface(box, 0.004);
  ASSERT_EQ(s.p_O.size(), s.n_O.size());
  EXPECT_NEAR(static_cast<double>(s.p_O.size()), area / (0.004 * 0.004), 2.0);
  for (std::size_t i = 0; i < s.p_O.size(); ++i) {
    EXPECT_GT(s.p_O[i].dot(s.n_O[i]), 0.0);  // outward, the box is centred at its origin
    EXPECT_LE((s.p_O[i].cwiseAbs() - half).maxCoeff(), 1e-9);
  }
  EXPECT_THROW(sample_surface(box, 0.0), InputError);
}

TEST(DepthSupport, TruePoseIsConfirmedAndAShiftedOneIsSeenThrough) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.6);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({R, Eigen::Vector3d(0.0, 0.0, 0.95), half});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  const SurfaceSamples s = sample_surface(box, 0.004);
  const DepthSupport truth = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.95}), depth, K, 0.004, 0.005, true);
  EXPECT_GT(truth.facing, 100);
  EXPECT_GT(truth.inliers, 0.95 * truth.measured);
  EXPECT_LT(truth.through_fraction(), 0.02);  // a few silhouette pixels round onto the floor
  EXPECT_EQ(truth.inlier_pixels.size(), static_cast<std::size_t>(truth.inliers));
  // 3 cm nearer the camera: the image sees the box's surface behind every sample.
  const DepthSupport near = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.92}), depth, K, 0.004, 0.005);
  EXPECT_EQ(near.inliers, 0);
  EXPECT_GT(near.through_fraction(), 0.9);
  // A sample hidden behind something nearer is neither confirmed nor contradicted.
  const DepthSupport behind = depth_support(s, testing::make_pose(R, {0.0, 0.0, 0.99}), depth, K, 0.004, 0.005);
  EXPECT_EQ(behind.through, 0);
}

TEST(RecognizeWithDepth, OneDetectionPerObjectAndNoneContradicted) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const std::vector<ObjectModel> models{testing::make_box_model(half, true)};
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  std::vector<GroundTruthObject> gt;
  Rng rng(7);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d::UnitZ(), 2 * M_PI * uniform01(rng)) *
                              testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.5 + 0.3 * uniform01(rng));
    const Eigen::Vector3d c(-0.2 + 0.2 * (i % 3), -0.1 + 0.2 * (i / 3), 0.95);
    scene.boxes.push_back({R, c, half});
    gt.push_back({i, 0, testing::make_pose(R, c), 1.0});
  }
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  RecognitionParams params;
  params.high_threshold = 3;
  const RecognitionResult r = recognize(models, depth, camera, params);
  const EvaluationResult e = evaluate(models, r, gt);
  EXPECT_GE(e.correct, 4);
  EXPECT_EQ(e.false_detections, 0);
  for (std::size_t a = 0; a < r.detected.size(); ++a)
    for (std::size_t b = a + 1; b < r.detected.size(); ++b)
      EXPECT_GT((r.detected[a].X_WO.translation() - r.detected[b].X_WO.translation()).norm(), half.minCoeff());
  // Without the image the same features give no more correct detections.
  params.verify = false;
  const EvaluationResult plain = evaluate(models, recognize(models, depth, camera, params), gt);
  EXPECT_LE(plain.correct, e.correct);
}

}  // namespace
}  // namespace binpick::recognition
