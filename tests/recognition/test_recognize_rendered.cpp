// End to end on ray-cast depth images: recognize() on boxes lying on a floor (features from the
// image by extract_features, then the Hough pipeline), evaluated against the poses rendered.
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "binpick/recognition/refine.hpp"

#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

TEST(RecognizeRendered, TiltedBoxesOnAFloorAreDetected) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const std::vector<ObjectModel> models{testing::make_box_model(half, true)};
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});  // the floor, 1 m in front of the camera
  std::vector<GroundTruthObject> gt;
  Rng rng(42);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d::UnitZ(), 2 * M_PI * uniform01(rng)) *
                              testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.5 + 0.3 * uniform01(rng));
    const Eigen::Vector3d c(-0.2 + 0.2 * (i % 3), -0.1 + 0.2 * (i / 3), 0.95);
    scene.boxes.push_back({R, c, half});
    gt.push_back({i, 0, testing::make_pose(R, c), 1.0});
  }
  Camera camera;  // X_WC = identity: world = camera frame here
  const DepthImage depth = test::render(scene, camera.intrinsics);
  RecognitionParams params;
  params.high_threshold = 3;  // a box shows at most three faces: three votes
  const RecognitionResult r = recognize(models, depth, camera, params);
  const EvaluationResult e = evaluate(models, r, gt);
  std::printf("rendered boxes: planes %d votes %lld detected %d correct %d false %d possible %d verify-rejected %d\n",
              r.stats.planes, r.stats.votes, r.stats.detected, e.correct, e.false_detections, r.stats.possible,
              r.stats.rejected_by_verify);
  // Measured: 4 of 6, none false; the other two show only two faces (one vote each).
  EXPECT_GE(e.correct, 4);
  EXPECT_EQ(e.false_detections, 0);
  EXPECT_GE(r.stats.planes, 12);
  // A single vote is a low peak when low_threshold is 1: the two-face boxes become possible objects.
  params.low_threshold = 1;
  const RecognitionResult r1 = recognize(models, depth, camera, params);
  const EvaluationResult e1 = evaluate(models, r1, gt);
  std::printf("low_threshold 1: detected %d possible %d undetected covered %d/%d\n", r1.stats.detected,
              r1.stats.possible, e1.undetected_covered, e1.undetected);
  EXPECT_EQ(e1.correct, e.correct);
  EXPECT_EQ(e1.undetected_covered, e1.undetected);
  for (const auto& o : e.objects) {
    if (o.correct) {
      EXPECT_LT(o.mssd_relative, 0.1);
    }
  }
}

TEST(SeeThroughFraction, TrueBoxIsConsistentAndAFloatingOneIsNot) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.6);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({R, Eigen::Vector3d(0.0, 0.0, 0.95), half});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  int samples = 0;
  EXPECT_LT(see_through_fraction(box, testing::make_pose(R, {0.0, 0.0, 0.95}), depth, K, 0.005, &samples), 0.05);
  EXPECT_GT(samples, 20);
  // The same box 0.15 m to the side, above bare floor: the sensor sees the floor behind it.
  EXPECT_GT(see_through_fraction(box, testing::make_pose(R, {0.15, 0.0, 0.95}), depth, K, 0.005), 0.9);
}

}  // namespace
}  // namespace binpick::recognition
