// End to end on ray-cast depth images: recognize() on boxes lying on a floor (features from the
// image by extract_features, then the Hough pipeline), evaluated against the poses rendered.
#include "binpick/core/error.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "../../recognition/src/refine.hpp"

#include "test_features_raycast.hpp"
#include "expect_throws.hpp"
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
  std::printf("low_threshold 1: detected %d possible %d undetected covered %d/%d\n", r1.stats.detected, r1.stats.possible,
              e1.undetected_covered, e1.undetected);
  EXPECT_EQ(e1.correct, e.correct);
  EXPECT_EQ(e1.undetected_covered, e1.undetected);
  for (const auto& o : e.objects) {
    if (o.correct) {
      EXPECT_LT(o.mssd_relative, 0.1);
    }
  }
}

void expect_same_result(const RecognitionResult& a, const RecognitionResult& b) {
  ASSERT_EQ(a.detected.size(), b.detected.size());
  for (std::size_t i = 0; i < a.detected.size(); ++i) {
    EXPECT_EQ(a.detected[i].X_WO.matrix(), b.detected[i].X_WO.matrix());
    EXPECT_EQ(a.detected[i].support, b.detected[i].support);
    EXPECT_EQ(a.detected[i].score, b.detected[i].score);
  }
  EXPECT_EQ(a.possible.size(), b.possible.size());
  EXPECT_EQ(a.stats.rejected_by_verify, b.stats.rejected_by_verify);
  EXPECT_EQ(a.stats.suppressed, b.stats.suppressed);
}

// Models compiled once and a workspace reused over frames give the one-shot results bit for bit: the
// workspace carries nothing from one frame into the next, and a recompiled model uses its own samples.
TEST(RecognizeRendered, CompiledModelsAndAReusedWorkspaceGiveTheOneShotResults) {
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  std::vector<ObjectModel> models{testing::make_box_model(half, true)};
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  Rng rng(7);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d::UnitZ(), 2 * M_PI * uniform01(rng)) *
                              testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.5 + 0.3 * uniform01(rng));
    scene.boxes.push_back({R, Eigen::Vector3d(-0.15 + 0.3 * (i % 2), -0.1 + 0.2 * (i / 2), 0.95), half});
  }
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  test::RaycastScene other = scene;
  other.boxes.pop_back();
  const DepthImage depth_other = test::render(other, camera.intrinsics);
  RecognitionParams params;
  params.high_threshold = 3;
  const RecognitionResult fresh = recognize(models, depth, camera, params);
  const RecognitionResult fresh_other = recognize(models, depth_other, camera, params);
  EXPECT_GE(fresh.detected.size(), 2u);
  EXPECT_EQ(fresh_other.detected.size() + 1, fresh.detected.size());

  const std::vector<RecognitionModel> compiled = compile(models, params);
  RecognitionWorkspace workspace;
  expect_same_result(fresh, recognize(compiled, depth, camera, params, workspace));
  expect_same_result(fresh_other, recognize(compiled, depth_other, camera, params, workspace));
  expect_same_result(fresh, recognize(compiled, depth, camera, params, workspace));

  // A box twice as long, compiled anew: its verification samples are its own.
  models[0] = testing::make_box_model(Eigen::Vector3d(0.10, 0.03, 0.02), true);
  const std::vector<RecognitionModel> longer = compile(models, params);
  expect_same_result(recognize(models, depth, camera, params), recognize(longer, depth, camera, params, workspace));
}

// A model compiled for other verification samples than the frame asks for is refused, by name.
TEST(RecognizeRendered, ModelCompiledWithOtherVerificationParametersIsRefused) {
  const std::vector<ObjectModel> models{testing::make_box_model(Eigen::Vector3d(0.05, 0.03, 0.02), true)};
  Camera camera;
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  const DepthImage depth = test::render(scene, camera.intrinsics);
  RecognitionParams params;
  const std::vector<RecognitionModel> compiled = compile(models, params);
  params.verification.sample_spacing = 0.005;
  RecognitionWorkspace workspace;
  BINPICK_EXPECT_THROWS_MESSAGE(recognize(compiled, depth, camera, params, workspace), InputError,
                                "recognition: model '" + models[0].name +
                                    "' was compiled with other verification parameters than the frame's (compile it with the "
                                    "same recognition parameters)");
}

// An object seen on one face only (the L-block's L face, nothing else visible): the noisy region's
// rectangle is turned 0.08 rad about the normal (as measured on light-section heaps); the image
// must turn the face's pose back into place.
TEST(RecognizeRendered, SingleFacePoseIsTurnedIntoPlaceByTheImage) {
  const ObjectModel block = testing::make_l_block_model();
  const std::vector<ObjectModel> models{block};
  const Pose X_CO = testing::make_pose(testing::rot(Eigen::Vector3d::UnitX(), M_PI / 2), Eigen::Vector3d(0.02, -0.01, 0.9));
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({X_CO.linear(), X_CO * Eigen::Vector3d(-0.03, 0, 0.005), Eigen::Vector3d(0.02, 0.03, 0.025)});
  scene.boxes.push_back({X_CO.linear(), X_CO * Eigen::Vector3d(0.02, 0, -0.01), Eigen::Vector3d(0.03, 0.03, 0.01)});
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  const PlanarFeature& front = block.planes[6];
  ASSERT_LT((X_CO.linear() * front.normal_O - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);
  ScenePlane seen = testing::scene_plane_of(front, X_CO);
  const Eigen::Matrix3d off = Eigen::AngleAxisd(0.08, seen.normal_C).toRotationMatrix();
  seen.rect_axis_u_C = off * seen.rect_axis_u_C;
  seen.rect_axis_v_C = off * seen.rect_axis_v_C;
  SceneFeatures features;
  features.planes.push_back(seen);
  RecognitionParams params;
  const RecognitionResult r = recognize_features(models, features, camera, params, &depth);
  ASSERT_EQ(r.detected.size(), 1u);
  const Pose X = r.detected[0].X_WO;
  EXPECT_LT(symmetric_rotation_angle(X.linear(), X_CO.linear(), block.symmetries), 0.02);
  EXPECT_LT((X.translation() - X_CO.translation()).norm(), 0.003);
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
