// Single-face poses from a face the model ignores for pair votes (the paper's base plane): an
// object lying upside down shows the camera that face only, and must still be detected.
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/face_poses.hpp"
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
  for (const Pose& X : poses) best = std::min(best, rotation_angle(X.linear(), X_CO.linear()) + (X.translation() - X_CO.translation()).norm());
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

}  // namespace
}  // namespace binpick::recognition
