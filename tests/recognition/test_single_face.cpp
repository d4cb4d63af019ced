// Single-face poses from a face the model ignores for pair votes (the paper's base plane): an
// object lying upside down shows the camera that face only, and must still be detected.
#include "binpick/recognition/evaluate.hpp"
#include "../../recognition/src/face_poses.hpp"
#include "binpick/recognition/recognize.hpp"

#include "test_features_raycast.hpp"
#include "test_l_blocks_scene.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

TEST(FacePoses, IgnoredFaceStillGivesItsPoses) {
  ObjectModel box = testing::make_box_model({0.05, 0.03, 0.02}, false);
  box.planes[0].ignore = true;  // no pair votes; the rectangle still fixes the pose
  const Pose X_CO = testing::make_pose(testing::rot({0.3, -0.5, 0.8}, 2.1), {0.01, -0.02, 0.9});
  const std::vector<Pose> poses = face_poses(box, 0, testing::scene_plane_of(box.planes[0], X_CO), 0.8, 0.004);
  ASSERT_EQ(poses.size(), 2u);
  double best = 10.0;
  for (const Pose& X : poses)
    best = std::min(best, rotation_angle(X.linear(), X_CO.linear()) + (X.translation() - X_CO.translation()).norm());
  EXPECT_LT(best, 1e-9);
}

// L-blocks with their L faces declared ignored (as the block's base plane is), lying with one L face
// towards the camera: no pair fixes their pose and the face they show casts no votes. Before the
// single-face path took ignored faces, only one of the four was detected (measured).
TEST(RecognizeWithDepth, ObjectsShowingOnlyAnIgnoredFaceAreDetected) {
  ObjectModel model = testing::make_l_block_model();
  model.planes[6].ignore = true;  // front (L)
  model.planes[7].ignore = true;  // back (L)
  const std::vector<ObjectModel> models{model};
  const testing::LBlocksOnSide blocks = testing::l_blocks_on_side();
  Camera camera;
  const DepthImage depth = test::render(blocks.scene, camera.intrinsics);
  const RecognitionResult r = recognize(models, depth, camera, RecognitionParams{});
  const EvaluationResult e = evaluate(models, r, blocks.truth);
  EXPECT_GE(e.correct, 3);
  EXPECT_EQ(e.false_detections, 0);
}

// Boxes tilted to show two large faces whole (the 10 x 6 cm top and a 10 x 4 cm side), turned
// about the view axis; the box model has its half turns as symmetries.
struct TiltedBoxes {
  std::vector<ObjectModel> models{testing::make_box_model({0.05, 0.03, 0.02}, true)};
  std::vector<GroundTruthObject> truth;
  RecognitionResult result;
};
TiltedBoxes recognize_tilted_boxes() {
  TiltedBoxes b;
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d::UnitZ(), 0.3 + 2.0 * i) * testing::rot(Eigen::Vector3d::UnitX(), 2.4);
    const Pose X_CO = testing::make_pose(R, {-0.15 + 0.15 * i, 0.05 * (i % 2), 0.9});
    scene.boxes.push_back({R, X_CO.translation(), Eigen::Vector3d(0.05, 0.03, 0.02)});
    b.truth.push_back({i, 0, X_CO, 1.0});
  }
  Camera camera;
  b.result = recognize(b.models, test::render(scene, camera.intrinsics), camera, RecognitionParams{});
  return b;
}

// A face's two turns that a symmetry of the model maps onto each other are one pose. Before they
// were folded they tied, no turn led by the margin, and the middle box was not detected (measured).
TEST(RecognizeWithDepth, SymmetricTurnsOfAFaceAreOnePose) {
  const TiltedBoxes b = recognize_tilted_boxes();
  const EvaluationResult e = evaluate(b.models, b.result, b.truth);
  EXPECT_EQ(e.correct, 3);
  EXPECT_EQ(e.false_detections, 0);
}

// Each box is posed from one of its faces; the verified pose holds the other face's plane, which
// is not posed again (without that, 12 face poses and 9 duplicates suppressed; measured).
TEST(RecognizeWithDepth, AVerifiedFacePoseHoldsTheObjectsOtherFaces) {
  const TiltedBoxes b = recognize_tilted_boxes();
  EXPECT_EQ(b.result.stats.faces_held, 3);
  EXPECT_EQ(b.result.stats.face_poses, 6);
  EXPECT_EQ(b.result.detected.size(), 3u);
}

}  // namespace
}  // namespace binpick::recognition
