#include "binpick/planning/kinematics.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

namespace binpick::planning {
namespace {

class ArmKinematics : public ::testing::Test {
 protected:
  void SetUp() override {
    arm = load_project_arm(BINPICK_SOURCE_DIR);
    arm.X_FG = flange_to_gripper(GripperModel{});
  }
  RobotModel arm;
};

TEST_F(ArmKinematics, ZeroPostureMatchesTheDatasheetGeometry) {
  // q = 0: upper arm vertical, forearm along +x; flange centre at x = 0.088 + 0.305 + 0.0865,
  // z = 0.2 + 0.13 + 0.31 + 0.04, flange normal along +x.
  const Pose X_BF = flange_pose(arm, std::vector<double>(6, 0.0));
  EXPECT_NEAR(X_BF.translation().x(), 0.4795, 1e-12);
  EXPECT_NEAR(X_BF.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(X_BF.translation().z(), 0.68, 1e-12);
  EXPECT_NEAR(X_BF.linear().col(2).x(), 1.0, 1e-12);
  // The wrist point reach with the arm stretched horizontally is the datasheet's 706 mm.
  std::vector<double> q(6, 0.0);
  q[1] = M_PI / 2;
  q[2] = M_PI / 2 - std::atan2(0.04, 0.305);  // U-to-B in line with the upper arm
  const std::vector<Pose> X_BL = link_poses(arm, q);
  EXPECT_NEAR(X_BL[5].translation().x(), 0.088 + 0.31 + std::hypot(0.305, 0.04), 1e-9);
  EXPECT_EQ(arm.dof(), 6);
  EXPECT_EQ(arm.links.size(), 8u);
}

TEST_F(ArmKinematics, IkReachesKnownPosesWithinATenthOfAMillimetre) {
  const std::vector<std::vector<double>> known = {
      {0.3, 0.6, 0.4, 0.2, 1.2, -0.5},
      {-1.0, 0.9, 0.2, -0.4, 0.9, 2.0},
      {1.6, 0.2, 0.8, 1.0, -1.0, 0.3},
      {0.0, 0.5, 0.3, 0.0, 1.3, 0.0},
  };
  for (const auto& q_known : known) {
    ASSERT_TRUE(within_limits(arm, q_known));
    const Pose target = gripper_pose(arm, q_known);
    const auto q = solve_ik_global(arm, target);
    ASSERT_TRUE(q.has_value());
    EXPECT_TRUE(within_limits(arm, *q));
    const Pose reached = gripper_pose(arm, *q);
    EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-4);
    EXPECT_LT(rotation_angle_between(reached.linear(), target.linear()), 1e-4);
    // Local IK from a nearby seed returns (nearly) the same joints: continuity along a line.
    std::vector<double> seed = q_known;
    for (double& v : seed) v += 0.05;
    const auto q_local = solve_ik(arm, target, seed);
    ASSERT_TRUE(q_local.has_value());
    for (int i = 0; i < 6; ++i) EXPECT_NEAR((*q_local)[i], q_known[i], 1e-4);
  }
}

TEST_F(ArmKinematics, JointLimitsAreRespected) {
  // A pose reached only with joint 2 beyond its lower limit (-65°): leaning back 80°.
  std::vector<double> q(6, 0.0);
  q[1] = -80.0 * M_PI / 180.0;
  ASSERT_FALSE(within_limits(arm, q));
  const Pose target = gripper_pose(arm, q);
  const auto sol = solve_ik_global(arm, target);
  if (sol) {
    // Another branch may reach it legally; it must then be within the limits.
    EXPECT_TRUE(within_limits(arm, *sol));
    EXPECT_LT((gripper_pose(arm, *sol).translation() - target.translation()).norm(), 1e-4);
  }
  // Out of reach entirely: no solution, not a clamped approximation.
  Pose far = Pose::Identity();
  far.translation() = Eigen::Vector3d(1.5, 0, 0.3);
  EXPECT_FALSE(solve_ik_global(arm, far).has_value());
  // Every returned solution of a sweep over the workspace stays inside the limits.
  const std::vector<double> lo = arm.lower_limits(), hi = arm.upper_limits();
  EXPECT_NEAR(lo[1], -1.1345, 1e-12);
  EXPECT_NEAR(hi[2], 4.4506, 1e-12);
  for (double x = 0.2; x <= 0.6; x += 0.1) {
    Pose down = Pose::Identity();
    down.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
    down.translation() = Eigen::Vector3d(x, 0.1, 0.1);
    const auto s = solve_ik_global(arm, down);
    ASSERT_TRUE(s.has_value()) << x;
    EXPECT_TRUE(within_limits(arm, *s));
  }
}

}  // namespace
}  // namespace binpick::planning
