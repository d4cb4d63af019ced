#include "binpick/sim/world.hpp"

#include "binpick/core/error.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::sim {
namespace {

using sim_test::make_box_model;
using sim_test::top_down_gripper;
using sim_test::top_down_plan;

/// These tests check the kinematic verdict (physical execution: physical_pick_test.cpp).
const ExecutionParams kinematic{.mode = ExecutionMode::kKinematic};

class PickExecution : public ::testing::Test {
 protected:
  void SetUp() override {
    world = std::make_unique<World>(sim_test::make_scene(1, LayoutKind::kExplicit), std::vector<ObjectModel>{make_box_model()});
    target = world->add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  }
  Eigen::Vector3d centre(int id) const { return world->ground_truth()[static_cast<std::size_t>(id)].X_WO.translation(); }
  std::unique_ptr<World> world;
  GripperModel gripper;
  int target = -1;
};

TEST_F(PickExecution, ClearPathPicksTheTarget) {
  const int far = world->add_object(0, pose_from_xyz_rpy({0.12, 0.08, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(world->settle().settled);
  const PickOutcome out = world->execute_pick(top_down_plan(centre(target), 0.06), gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kSuccess) << out.detail;
  EXPECT_EQ(out.grasped, target);
  EXPECT_EQ(out.hit_object, -1);
  EXPECT_FALSE(out.hit_bin);
  EXPECT_EQ(world->in_bin(), std::vector<int>{far});
  EXPECT_FALSE(world->ground_truth()[static_cast<std::size_t>(target)].in_bin);
  EXPECT_TRUE(out.resettle.settled);
}

TEST_F(PickExecution, FingerHitsTheNeighbourBesideTheTarget) {
  // The neighbour's -y face is 15 mm from the target's +y face: inside the +y finger's path.
  const int neighbour = world->add_object(0, pose_from_xyz_rpy({0, 0.055, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(world->settle().settled);
  const Eigen::Vector3d before = centre(neighbour);
  const double start = centre(target).z() + 0.25;
  const PickOutcome out = world->execute_pick(top_down_plan(centre(target), 0.06), gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kCollision) << out.detail;
  EXPECT_EQ(out.hit_object, neighbour);
  EXPECT_FALSE(out.hit_bin);
  EXPECT_EQ(out.hit_part, "finger");
  EXPECT_EQ(out.grasped, -1);
  // The fingertip (5 mm past the grasp centre) meets the neighbour's top (its centre + 15 mm,
  // ~30 mm once settled) when the grasp centre is 5 mm above it; the approach starts 25 cm above
  // the target's centre. Within 1.5 samples (2 mm each, 0.008 of the path).
  const double top = before.z() + 0.015;
  EXPECT_NEAR(out.at_fraction, (start - (top + 0.005)) / 0.25, 0.012);
  EXPECT_GT(out.penetration, 0.0);
  // Both objects stay in the bin; the neighbour was pushed a little at most.
  EXPECT_EQ(world->in_bin(), (std::vector<int>{target, neighbour}));
  EXPECT_LT((centre(neighbour) - before).norm(), 0.02);
}

TEST_F(PickExecution, NarrowOpeningLandsTheFingersOnTheIntendedObject) {
  // Jaws narrower than the part: it cannot be captured, so the fingers landing on it are a
  // collision with it (it is not the object being grasped).
  ASSERT_TRUE(world->settle().settled);
  const PickOutcome out = world->execute_pick(top_down_plan(centre(target), 0.035), gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kCollision) << out.detail;
  EXPECT_EQ(out.hit_object, target);
  EXPECT_EQ(out.hit_part, "finger");
  EXPECT_EQ(world->in_bin(), std::vector<int>{target});
}

TEST_F(PickExecution, GraspPoseOutsideToleranceIsAGraspMiss) {
  ASSERT_TRUE(world->settle().settled);
  // 15 mm off along the jaw axis: the -y finger clears the part (opening 80 mm), capture fails.
  const PickOutcome out =
      world->execute_pick(top_down_plan(centre(target) + Eigen::Vector3d(0, 0.015, 0), 0.08), gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kGraspMiss) << out.detail;
  EXPECT_EQ(out.grasped, -1);
  EXPECT_NE(out.detail.find("nearest object 0"), std::string::npos) << out.detail;
  // 8 mm off: within the 10 mm tolerance.
  const PickOutcome ok =
      world->execute_pick(top_down_plan(centre(target) + Eigen::Vector3d(0, 0.008, 0), 0.08), gripper, kinematic);
  EXPECT_EQ(ok.kind, PickOutcome::kSuccess) << ok.detail;
}

TEST_F(PickExecution, DescentIntoTheWallHitsTheBin) {
  ASSERT_TRUE(world->settle().settled);
  // Over the +x wall (inner face at x = 0.2): the palm (±40 mm in x) comes down on the wall top.
  const PickOutcome out = world->execute_pick(top_down_plan({0.2, 0.0, 0.05}, 0.06), gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kCollision) << out.detail;
  EXPECT_TRUE(out.hit_bin);
  EXPECT_EQ(out.hit_object, -1);
  EXPECT_LT(out.at_fraction, 1.0);
}

TEST_F(PickExecution, ArmBoxesAreSweptToo) {
  const int neighbour = world->add_object(0, pose_from_xyz_rpy({0.1, -0.06, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(world->settle().settled);
  PickPlan plan = top_down_plan(centre(target), 0.06);
  // A fake forearm box that reaches down onto the neighbour at the last approach waypoint only.
  OrientedBox link;
  link.half_extents = {0.02, 0.02, 0.02};
  link.X_AB.translation() = centre(neighbour) + Eigen::Vector3d(0, 0, 0.03);
  for (auto& w : plan.approach) w.arm_boxes_W = {OrientedBox{pose_from_xyz_rpy({0.1, -0.06, 0.3}, {0, 0, 0}), link.half_extents}};
  plan.approach.back().arm_boxes_W = {link};
  const PickOutcome out = world->execute_pick(plan, gripper, kinematic);
  EXPECT_EQ(out.kind, PickOutcome::kCollision) << out.detail;
  EXPECT_EQ(out.hit_object, neighbour);
  EXPECT_EQ(out.hit_part, "link_0");
}

TEST_F(PickExecution, NoPlanIsNotExecutedAndBadPlansAreRejected) {
  PickPlan none;
  EXPECT_EQ(world->execute_pick(none, gripper, kinematic).kind, PickOutcome::kNotExecuted);
  PickPlan bad = top_down_plan({0, 0, 0.02}, 0.06);
  bad.approach[2].X_WG.translation().x() = std::nan("");
  EXPECT_THROW(world->execute_pick(bad, gripper, kinematic), InputError);
  EXPECT_THROW(world->execute_pick(top_down_plan({0, 0, 0.02}, 0.5), gripper, kinematic), InputError);
}

}  // namespace
}  // namespace binpick::sim
