#include "binpick/sim/grasp_capture.hpp"

#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::sim {
namespace {

class GraspCapture : public ::testing::Test {
 protected:
  ObjectModel model = sim_test::make_box_model();
  GripperModel gripper;
  Pose X_WO = pose_from_xyz_rpy({0.01, -0.02, 0.015}, {0, 0, 0});
  Pose grasp_at(const Eigen::Vector3d& offset) const { return sim_test::top_down_gripper(X_WO.translation() + offset); }
};

TEST_F(GraspCapture, CentredGraspIsCaptured) {
  const CaptureResult r = evaluate_capture(model, X_WO, grasp_at({0, 0, 0}), 0.06, gripper);
  EXPECT_TRUE(r.captured);
  EXPECT_EQ(r.grasp, 0);
  EXPECT_NEAR(r.along_jaw, 0.0, 1e-12);
  EXPECT_NEAR(r.contact_width, 0.04, 1e-12);
}

TEST_F(GraspCapture, AlongJawTolerance) {
  EXPECT_TRUE(evaluate_capture(model, X_WO, grasp_at({0, 0.009, 0}), 0.06, gripper).captured);
  const CaptureResult r = evaluate_capture(model, X_WO, grasp_at({0, 0.011, 0}), 0.06, gripper);
  EXPECT_FALSE(r.captured);
  EXPECT_NEAR(r.along_jaw, 0.011, 1e-9);
}

TEST_F(GraspCapture, AcrossJawTolerance) {
  EXPECT_TRUE(evaluate_capture(model, X_WO, grasp_at({0.006, 0, 0.006}), 0.06, gripper).captured);   // 8.5 mm
  EXPECT_FALSE(evaluate_capture(model, X_WO, grasp_at({0.008, 0, 0.008}), 0.06, gripper).captured);  // 11.3 mm
}

TEST_F(GraspCapture, AngleTolerance) {
  const Pose small = grasp_at({0, 0, 0}) * pose_from_xyz_rpy({0, 0, 0}, {0, 0, 0.2});
  const Pose large = grasp_at({0, 0, 0}) * pose_from_xyz_rpy({0, 0, 0}, {0, 0, 0.3});
  EXPECT_TRUE(evaluate_capture(model, X_WO, small, 0.06, gripper).captured);
  const CaptureResult r = evaluate_capture(model, X_WO, large, 0.06, gripper);
  EXPECT_FALSE(r.captured);
  EXPECT_NEAR(r.angle, 0.3, 1e-9);
}

TEST_F(GraspCapture, ReversedJawAxisIsTheSameGrasp) {
  const Pose flipped = grasp_at({0, 0, 0}) * pose_from_xyz_rpy({0, 0, 0}, {0, 0, M_PI});
  EXPECT_TRUE(evaluate_capture(model, X_WO, flipped, 0.06, gripper).captured);
}

TEST_F(GraspCapture, OpeningNarrowerThanTheContactsMisses) {
  EXPECT_FALSE(evaluate_capture(model, X_WO, grasp_at({0, 0, 0}), 0.035, gripper).captured);
}

TEST_F(GraspCapture, SymmetryFindsTheGraspOnARotatedObject) {
  // Rotated by pi about x: the grasp centre, if off-centre in z, maps to the other side.
  model.grasps[0].contact_a_O.z() = 0.008;
  model.grasps[0].contact_b_O.z() = 0.008;
  const Pose X_WO_flipped = X_WO * pose_from_xyz_rpy({0, 0, 0}, {M_PI, 0, 0});
  const Pose G = grasp_at({0, 0, 0.008});
  EXPECT_TRUE(evaluate_capture(model, X_WO, G, 0.06, gripper).captured);
  EXPECT_TRUE(evaluate_capture(model, X_WO_flipped, G, 0.06, gripper).captured);
  model.symmetries = {Eigen::Matrix3d::Identity()};
  EXPECT_FALSE(evaluate_capture(model, X_WO_flipped, G, 0.06, gripper).captured);
}

TEST_F(GraspCapture, ModelWithoutGraspsIsNeverCaptured) {
  model.grasps.clear();
  EXPECT_FALSE(evaluate_capture(model, X_WO, grasp_at({0, 0, 0}), 0.06, gripper).captured);
}

}  // namespace
}  // namespace binpick::sim
