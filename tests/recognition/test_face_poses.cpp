// Poses from one whole face (the face's rectangle fixes the pose up to its half turn) and
// near-symmetries (half turns that keep most of a model's surface): known answers on small models,
// and end to end on a ray-cast scene whose objects show one face only.
#include "../../recognition/src/face_poses.hpp"
#include "../../recognition/src/flips.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "../../recognition/src/pairs.hpp"
#include "binpick/recognition/recognize.hpp"

#include "test_features_raycast.hpp"
#include "test_l_blocks_scene.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

TEST(FacePoses, WholeFaceGivesTheTrueRotationAndItsHalfTurn) {
  const ObjectModel box = testing::make_box_model({0.05, 0.03, 0.02}, false);
  const Pose X_CO = testing::make_pose(testing::rot({0.3, -0.5, 0.8}, 2.1), {0.01, -0.02, 0.9});
  const ScenePlane top = testing::scene_plane_of(box.planes[0], X_CO);  // 0.1 x 0.06: not square
  const std::vector<Pose> poses = face_poses(box, 0, top, 0.8, 0.004);
  ASSERT_EQ(poses.size(), 2u);
  double best = 10.0;
  for (const Pose& X : poses) {
    best = std::min(best, rotation_angle(X.linear(), X_CO.linear()) + (X.translation() - X_CO.translation()).norm());
    // Every pose puts the face onto the scene plane.
    EXPECT_NEAR((X.linear() * box.planes[0].normal_O).dot(top.normal_C), 1.0, 1e-9);
    EXPECT_NEAR((X * box.planes[0].rect_center_O - top.rect_center_C).norm(), 0.0, 1e-9);
  }
  EXPECT_LT(best, 1e-9);
  EXPECT_NEAR(rotation_angle(poses[0].linear(), poses[1].linear()), M_PI, 1e-9);
}

TEST(FacePoses, PartlySeenOrOversizedFaceGivesNone) {
  const ObjectModel box = testing::make_box_model({0.05, 0.03, 0.02}, false);
  const Pose X_CO = testing::make_pose(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.9});
  ScenePlane top = testing::scene_plane_of(box.planes[0], X_CO);
  top.rect_half_u = 0.6 * box.planes[0].rect_half_u;  // half the face hidden: its edges are not the face's
  EXPECT_TRUE(face_poses(box, 0, top, 0.8, 0.004).empty());
  top.rect_half_u = box.planes[0].rect_half_u + 0.01;  // larger than the face: another surface
  EXPECT_TRUE(face_poses(box, 0, top, 0.8, 0.004).empty());
  EXPECT_TRUE(face_poses(box, 17, top, 0.8, 0.004).empty());  // no such face
}

TEST(FacePoses, SquareFaceGivesFourTurns) {
  const ObjectModel cube = testing::make_box_model({0.03, 0.03, 0.03}, false);
  const Pose X_CO = testing::make_pose(testing::rot({1, 2, 3}, 0.7), {0.0, 0.0, 0.9});
  EXPECT_EQ(face_poses(cube, 0, testing::scene_plane_of(cube.planes[0], X_CO), 0.8, 0.004).size(), 4u);
}

TEST(NearSymmetries, ExactSymmetryIsNoneAndAPlateWithAnOffCentreTabHasOne) {
  // A box with an exact half-turn symmetry about each axis is not "near" symmetric (nothing moves).
  const ObjectModel box = testing::make_box_model({0.05, 0.03, 0.02}, false);
  EXPECT_TRUE(near_symmetries(box, sample_surface(box, 0.004), sample_surface(box, 0.0015), 0.0025, 0.6).empty());

  // A long plate with a small tab off its centre: the half turn about the plate normal keeps the
  // plate and moves only the tab.
  ObjectModel plate = testing::make_box_model({0.06, 0.03, 0.005}, false);
  TriangleMesh tab = make_box_mesh({0.005, 0.005, 0.005});
  plate.mesh.append(tab.transformed(testing::make_pose(Eigen::Matrix3d::Identity(), {0.03, 0.0, 0.01})));
  const SurfaceSamples samples = sample_surface(plate, 0.004);
  const auto flips = near_symmetries(plate, samples, sample_surface(plate, 0.0015), 0.0025, 0.6);
  ASSERT_FALSE(flips.empty());
  bool about_normal = false;
  for (const auto& f : flips) {
    EXPECT_GE(f.symmetric_fraction, 0.6);
    EXPECT_LT(f.symmetric_fraction, 1.0);
    EXPECT_FALSE(f.distinct.p_O.empty());
    const Eigen::AngleAxisd aa(f.S_O.linear());
    if (std::abs(aa.axis().z()) > 0.99) about_normal = true;
  }
  EXPECT_TRUE(about_normal);
}

TEST(NearSymmetries, DistinctScorePrefersTheTruePoseOverItsTwin) {
  ObjectModel plate = testing::make_box_model({0.06, 0.03, 0.005}, false);
  plate.mesh.append(
      make_box_mesh({0.005, 0.005, 0.005}).transformed(testing::make_pose(Eigen::Matrix3d::Identity(), {0.03, 0.0, 0.01})));
  const auto flips = near_symmetries(plate, sample_surface(plate, 0.004), sample_surface(plate, 0.0015), 0.0025, 0.6);
  ASSERT_FALSE(flips.empty());
  // The plate lying flat under the camera, tab up; the image is ray-cast from the plate and the tab.
  const Eigen::Matrix3d R = testing::rot({1, 0, 0}, M_PI);  // object z towards the camera
  const Pose X_CO = testing::make_pose(R, {0.0, 0.0, 0.9});
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({R, Eigen::Vector3d(0.0, 0.0, 0.9), Eigen::Vector3d(0.06, 0.03, 0.005)});
  scene.boxes.push_back({R, X_CO * Eigen::Vector3d(0.03, 0.0, 0.01), Eigen::Vector3d(0.005, 0.005, 0.005)});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  for (const auto& f : flips) {
    const double truth = distinct_score(f, X_CO, depth, K, 0.004, 0.005, 3.0);
    const double twin = distinct_score(f, X_CO * f.S_O, depth, K, 0.004, 0.005, 3.0);
    EXPECT_GT(truth, twin);
  }
}

TEST(DepthSupport, SampleRoundedAcrossAnEdgeIsNotSeenThrough) {
  // A box on the floor; its pose shifted by one pixel sideways puts the silhouette samples over
  // the floor, but their 3x3 neighbourhoods still touch the box: no contradiction.
  const Eigen::Vector3d half(0.05, 0.03, 0.02);
  const ObjectModel box = testing::make_box_model(half, true);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.95), half});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  const SurfaceSamples s = sample_surface(box, 0.004);
  const DepthSupport shifted =
      depth_support(s, testing::make_pose(Eigen::Matrix3d::Identity(), {0.0009, 0.0, 0.95}), depth, K, 0.004, 0.005);
  EXPECT_EQ(shifted.through, 0);
  // Shifted by a centimetre the image really sees the floor where the box would be.
  const DepthSupport far =
      depth_support(s, testing::make_pose(Eigen::Matrix3d::Identity(), {0.01, 0.0, 0.95}), depth, K, 0.004, 0.005);
  EXPECT_GT(far.through, 10);
}

}  // namespace
}  // namespace binpick::recognition

namespace binpick::recognition {
namespace {

// End to end: L-blocks lying on their side show the camera only the L-shaped face (and edges), so
// no feature pair fixes their pose; the whole face and the image do.
TEST(RecognizeWithDepth, ObjectsShowingOneWholeFaceAreDetected) {
  const std::vector<ObjectModel> models{testing::make_l_block_model()};
  const testing::LBlocksOnSide blocks = testing::l_blocks_on_side();
  Camera camera;
  const DepthImage depth = test::render(blocks.scene, camera.intrinsics);
  const RecognitionResult r = recognize(models, depth, camera, RecognitionParams{});
  const EvaluationResult e = evaluate(models, r, blocks.truth);
  EXPECT_GE(e.correct, 3);
  EXPECT_EQ(e.false_detections, 0);
  // Without the image (the paper's method) a single face gives nothing.
  RecognitionParams plain;
  plain.verify = false;
  EXPECT_EQ(evaluate(models, recognize(models, depth, camera, plain), blocks.truth).correct, 0);
}

}  // namespace
}  // namespace binpick::recognition
