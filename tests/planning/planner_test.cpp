#include "binpick/planning/environment.hpp"
#include "binpick/planning/kinematics.hpp"
#include "binpick/planning/planner.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/gripper.hpp"
#include "planning_fixtures.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

namespace binpick::planning {
namespace {

using testing::at;
using testing::Fig16;

// The paper's planner: the gripper only, one approach direction per grasp.
PlanningParams gripper_only() {
  PlanningParams p;
  p.arm = false;
  p.approach_rotations = 0;
  return p;
}

TEST(PlanPick, Fig16PossibleObjectBlocksTheTopObjectSoTheNextIsPicked) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  const PickPlan plan = plan_pick(s.models, s.detected, env, gripper_only(), nullptr);
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.target, 1);
  ASSERT_EQ(plan.rejected.size(), 1u);
  const Rejection& r = plan.rejected[0];
  EXPECT_EQ(r.candidate, 0);
  EXPECT_EQ(r.reason, "collision");
  EXPECT_EQ(r.part, "finger_+y");
  EXPECT_EQ(r.hit_kind, BoxKind::kUncertain);
  EXPECT_EQ(r.hit_source, 0);
  // The fingertip (5 mm past the grasp centre at z = 0.06) meets object 3's top (z = 0.06)
  // 5 mm before the grasp: 1 - 0.005 / 0.25.
  EXPECT_NEAR(r.at_fraction, 0.98, 1e-3);
  EXPECT_NEAR(plan.X_WG_grasp.translation().x(), -0.10, 1e-12);
  EXPECT_NEAR(plan.X_WG_grasp.linear().col(2).z(), -1.0, 1e-12);  // straight down
  EXPECT_DOUBLE_EQ(plan.jaw_opening, 0.07);
}

TEST(PlanPick, Fig16DetectedOnlyPicksTheBlockedObject) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{});
  const PickPlan plan = plan_pick(s.models, s.detected, env, gripper_only(), nullptr);
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.target, 0);
  EXPECT_TRUE(plan.rejected.empty());
}

TEST(PlanPick, Fig16KnownConditionAlsoAvoidsObject3) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kKnown, BinParams{}, s.known);
  const PickPlan plan = plan_pick(s.models, s.detected, env, gripper_only(), nullptr);
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.target, 1);
  ASSERT_EQ(plan.rejected.size(), 1u);
  EXPECT_EQ(plan.rejected[0].hit_kind, BoxKind::kKnown);
  EXPECT_EQ(plan.rejected[0].hit_source, 2);
}

TEST(PlanPick, WaypointsRunDownTheLineAndBackUp) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{});
  PlanningParams p = gripper_only();
  const PickPlan plan = plan_pick(s.models, s.detected, env, p, nullptr);
  ASSERT_TRUE(plan.found);
  ASSERT_EQ(plan.approach.size(), 126u);  // 0.25 m in 2 mm steps
  ASSERT_EQ(plan.lift.size(), 126u);
  EXPECT_NEAR(plan.approach.front().X_WG.translation().z(), 0.06 + 0.25, 1e-12);
  EXPECT_TRUE(plan.approach.back().X_WG.isApprox(plan.X_WG_grasp));
  EXPECT_TRUE(plan.lift.front().X_WG.isApprox(plan.X_WG_grasp));
  EXPECT_NEAR(plan.lift.back().X_WG.translation().z(), 0.06 + 0.25, 1e-12);
  for (std::size_t i = 1; i < plan.approach.size(); ++i)
    EXPECT_LE((plan.approach[i].X_WG.translation() - plan.approach[i - 1].X_WG.translation()).norm(), 0.002 + 1e-12);
}

// A 2 mm plate across the line of the only candidate, well above it: must be found.
TEST(PlanPick, TwoMillimetrePlateAcrossThePathIsDetected) {
  Fig16 s;
  std::vector<DetectedObject> only{s.detected[1]};
  for (double thickness : {0.002, 0.0001}) {
    Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
    EnvironmentBox plate;
    plate.box_W.X_AB = at(-0.10, 0.0, 0.20);
    plate.box_W.half_extents = Eigen::Vector3d(0.01, 0.01, 0.5 * thickness);
    plate.kind = BoxKind::kUncertain;
    plate.source = 7;
    env.boxes.push_back(plate);
    const PickPlan plan = plan_pick(s.models, only, env, gripper_only(), nullptr);
    EXPECT_FALSE(plan.found) << thickness;
    ASSERT_EQ(plan.rejected.size(), 1u);
    EXPECT_EQ(plan.rejected[0].part, "palm");
    EXPECT_EQ(plan.rejected[0].hit_source, 7);
    // The palm's underside (0.065 m behind G) meets the plate's top (0.20 + t/2) with G at
    // 0.135 + t/2, i.e. s = 0.115 + t/2 above the grasp at z = 0.02.
    EXPECT_NEAR(plan.rejected[0].at_fraction, 1.0 - (0.115 + 0.5 * thickness) / 0.25, 1e-9);
  }
  // A vertical 2 mm sheet between the fingers' paths is hit by the palm, not missed.
  Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
  EnvironmentBox sheet;
  sheet.box_W.X_AB = at(-0.10, 0.0, 0.15);
  sheet.box_W.half_extents = Eigen::Vector3d(0.001, 0.001, 0.02);
  sheet.kind = BoxKind::kReliable;
  sheet.source = 9;
  env.boxes.push_back(sheet);
  const PickPlan plan = plan_pick(s.models, only, env, gripper_only(), nullptr);
  EXPECT_FALSE(plan.found);
}

TEST(PlanPick, PlateJustBesideThePathIsNotACollision) {
  Fig16 s;
  std::vector<DetectedObject> only{s.detected[1]};
  Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
  EnvironmentBox plate;
  // Palm spans x in [-0.14, -0.06]: the plate starts 0.5 mm beyond it.
  plate.box_W.X_AB = at(-0.10 + 0.04 + 0.0005 + 0.01, 0.0, 0.20);
  plate.box_W.half_extents = Eigen::Vector3d(0.01, 0.01, 0.001);
  env.boxes.push_back(plate);
  EXPECT_TRUE(plan_pick(s.models, only, env, gripper_only(), nullptr).found);
}

TEST(PlanPick, PossibleInflationGrowsOnlyUncertainBoxes) {
  Fig16 s;
  std::vector<DetectedObject> only{s.detected[1]};
  // A plate 0.5 mm beside the palm (its x half-extent from the grasp line at x = -0.10): 1 mm of
  // inflation reaches the palm, 0.4 mm does not.
  const double palm_half_x = GripperModel{}.palm_half_extents.x();
  for (const BoxKind kind : {BoxKind::kUncertain, BoxKind::kReliable}) {
    Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
    EnvironmentBox plate;
    plate.box_W.X_AB = at(-0.10 + palm_half_x + 0.0005 + 0.01, 0.0, 0.20);
    plate.box_W.half_extents = Eigen::Vector3d(0.01, 0.01, 0.001);
    plate.kind = kind;
    plate.source = 3;
    env.boxes.push_back(plate);
    PlanningParams p = gripper_only();
    p.possible_inflation = 0.0004;
    EXPECT_TRUE(plan_pick(s.models, only, env, p, nullptr).found);
    p.possible_inflation = 0.001;
    const PickPlan plan = plan_pick(s.models, only, env, p, nullptr);
    EXPECT_EQ(plan.found, kind == BoxKind::kReliable);
    if (kind == BoxKind::kUncertain) {
      ASSERT_FALSE(plan.rejected.empty());
      EXPECT_EQ(plan.rejected[0].hit_source, 3);
    }
  }
  PlanningParams bad = gripper_only();
  bad.possible_inflation = -0.001;
  const Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
  EXPECT_THROW((void)plan_pick(s.models, only, env, bad, nullptr), InputError);
}

TEST(PlanPick, ZeroCandidatesIsNoSafePickWithoutReasons) {
  Fig16 s;
  const Environment env = build_environment(s.models, {}, s.possible, Condition::kDetectedPossible, BinParams{});
  const PickPlan plan = plan_pick(s.models, {}, env, gripper_only(), nullptr);
  EXPECT_FALSE(plan.found);
  EXPECT_EQ(plan.target, -1);
  EXPECT_TRUE(plan.rejected.empty());
}

TEST(PlanPick, FloorBlocksFingersReachingBelowIt) {
  Fig16 s;
  std::vector<DetectedObject> low{s.detected[1]};
  low[0].X_WO = at(-0.10, 0.0, 0.002);  // grasp centre 2 mm above the floor, tips 3 mm below it
  const Environment env = build_environment(s.models, low, {}, Condition::kDetected, BinParams{});
  const PickPlan plan = plan_pick(s.models, low, env, gripper_only(), nullptr);
  EXPECT_FALSE(plan.found);
  ASSERT_EQ(plan.rejected.size(), 1u);
  EXPECT_EQ(plan.rejected[0].hit_kind, BoxKind::kBin);
  EXPECT_EQ(plan.rejected[0].hit_source, 0);
}

TEST(PlanPick, TiltedJawAxisGivesTiltedApproachAndSteepOnesNone) {
  ObjectModel m = testing::block_model();
  const Pose X_WO = at(0, 0, 0.05) * Pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  const auto grasps = grasp_candidates(m, X_WO, false);
  ASSERT_EQ(grasps.size(), 1u);
  EXPECT_NEAR(grasps[0].tilt, 0.5, 1e-9);
  EXPECT_NEAR(grasps[0].X_WG.linear().col(1).dot(X_WO.linear() * Eigen::Vector3d::UnitY()), 1.0, 1e-12);
  EXPECT_EQ(grasp_candidates(m, X_WO, true).size(), 2u);
  const Pose steep = at(0, 0, 0.05) * Pose(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(grasp_candidates(m, steep, false).empty());
}

// The model lists its grasps best first: every approach of grasp 0 comes before grasp 1's, even
// when grasp 1 is the more vertical.
TEST(GraspCandidates, ModelGraspOrderComesBeforeTilt) {
  ObjectModel m = testing::block_model();  // grasp 0: jaw along y_O
  GraspPoint along_x;
  along_x.contact_a_O = Eigen::Vector3d(-0.05, 0, 0);
  along_x.contact_b_O = Eigen::Vector3d(0.05, 0, 0);
  along_x.jaw_opening = 0.11;
  m.grasps.push_back(along_x);
  const Pose X_WO = at(0, 0, 0.05) * Pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  const auto c = grasp_candidates(m, X_WO, false);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].grasp, 0);
  EXPECT_NEAR(c[0].tilt, 0.5, 1e-9);
  EXPECT_EQ(c[1].grasp, 1);
  EXPECT_NEAR(c[1].tilt, 0.0, 1e-9);
}

// A synthesized grasp allows the approaches within approach_range of approach_O only: turned
// towards straight down as far as the range allows, and the turns beyond it left out.
TEST(GraspCandidates, ApproachRangeBoundsTheDirections) {
  ObjectModel m = testing::block_model();  // jaw along y_O
  const Pose X_WO = at(0, 0, 0.05);
  m.grasps[0].approach_O = Eigen::Vector3d(0, 0, -1);  // moving down
  m.grasps[0].approach_range = 0.0;
  EXPECT_EQ(grasp_candidates(m, X_WO, false, 2, 0.349).size(), 1u) << "exactly approach_O";
  m.grasps[0].approach_range = 0.4;
  const auto three = grasp_candidates(m, X_WO, false, 2, 0.349);
  ASSERT_EQ(three.size(), 3u) << "0 and +-20 deg; +-40 deg lie outside the range";
  EXPECT_NEAR(three[0].tilt, 0.0, 1e-9);
  EXPECT_NEAR(three[1].tilt, 0.349, 1e-9);
  m.grasps[0].approach_O = Eigen::Vector3d(1, 0, 0);  // moving sideways
  m.grasps[0].approach_range = 0.7;
  const auto one = grasp_candidates(m, X_WO, false, 2, 0.349);
  ASSERT_EQ(one.size(), 1u) << "turned 0.7 rad down; 0.35 rad is tilted more than 60 deg";
  EXPECT_NEAR(one[0].tilt, M_PI / 2 - 0.7, 1e-9);
  EXPECT_NEAR(one[0].X_WG.linear().col(2).x(), std::cos(0.7), 1e-9);
}

// Symmetries rotate about the model's symmetry centre, not its origin.
TEST(GraspCandidates, SymmetricImagesTurnAboutTheSymmetryCentre) {
  ObjectModel m = testing::block_model();
  m.grasps[0].contact_a_O = Eigen::Vector3d(0.02, -0.03, 0);
  m.grasps[0].contact_b_O = Eigen::Vector3d(0.02, 0.03, 0);
  m.symmetries = {Eigen::Matrix3d::Identity(), Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
  m.symmetry_center_O = Eigen::Vector3d(0.01, 0, 0);
  const auto c = grasp_candidates(m, at(0, 0, 0.05), false);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR((c[0].X_WG.translation() - Eigen::Vector3d(0.02, 0, 0.05)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c[1].X_WG.translation() - Eigen::Vector3d(0.0, 0, 0.05)).norm(), 0.0, 1e-12);
}

// A flat block under an overhanging box: the vertical line is blocked; the approach turned about
// the jaw axis (here leaning in x) passes beside it. Turning never tilts the jaw axis itself.
TEST(PlanPick, TurnedApproachPassesAnOverhangAndStartsAboveTheRim) {
  const std::vector<ObjectModel> models{testing::block_model()};
  DetectedObject o;
  o.X_WO = at(0.0, 0.0, 0.02);
  const BinParams bin;  // 0.40 x 0.30 x 0.20
  Environment env = build_environment(models, {o}, {}, Condition::kDetected, bin);
  EnvironmentBox overhang;
  overhang.box_W.X_AB = at(0.0, 0.0, 0.15);
  overhang.box_W.half_extents = Eigen::Vector3d(0.03, 0.05, 0.01);
  overhang.kind = BoxKind::kReliable;
  overhang.source = 7;
  env.boxes.push_back(overhang);
  PlanningParams p = gripper_only();
  const PickPlan straight = plan_pick(models, {o}, env, p, nullptr);
  EXPECT_FALSE(straight.found);
  ASSERT_EQ(straight.rejected.size(), 1u);
  EXPECT_EQ(straight.rejected[0].hit_source, 7);

  p.approach_rotations = 2;
  p.approach_rotation_step = 0.349;
  const PickPlan turned = plan_pick(models, {o}, env, p, nullptr);
  ASSERT_TRUE(turned.found);
  EXPECT_EQ(turned.rejected.size(), 3u);  // 0 and ±20° hit the overhang
  for (const Rejection& r : turned.rejected) EXPECT_EQ(r.hit_source, 7) << r.detail;
  const Eigen::Matrix3d R = turned.X_WG_grasp.linear();
  EXPECT_NEAR(std::acos(-R.col(2).z()), 0.698, 1e-9);
  EXPECT_NEAR(std::abs(R.col(1).y()), 1.0, 1e-12);  // the jaw axis is still the block's y
  // At 40° a 0.25 m line would start with the fingertips below the rim: it is lengthened.
  double low = std::numeric_limits<double>::infinity();
  for (const OrientedBox& b : gripper_boxes_G(p.gripper, models[0].grasps[0].jaw_opening)) {
    const OrientedBox w = b.transformed(turned.approach.front().X_WG);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1 ? 1 : -1) * w.half_extents.x(), (c & 2 ? 1 : -1) * w.half_extents.y(),
                                   (c & 4 ? 1 : -1) * w.half_extents.z());
      low = std::min(low, (w.X_AB * corner).z());
    }
  }
  EXPECT_NEAR(low, bin.inner_size.z() + 0.01, 1e-6);
  const double approach = (turned.approach.front().X_WG.translation() - turned.X_WG_grasp.translation()).norm();
  EXPECT_GT(approach, p.approach_height);
  EXPECT_GE((turned.lift.back().X_WG.translation() - turned.X_WG_grasp.translation()).norm(), approach - 1e-9);
}

TEST(PlanPick, RankerIsPluggableAndChecked) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{});
  const Ranker lowest_first = [](const auto&, const auto& detected) {
    std::vector<int> o(detected.size());
    for (std::size_t i = 0; i < o.size(); ++i) o[i] = static_cast<int>(o.size() - 1 - i);
    return o;
  };
  EXPECT_EQ(plan_pick(s.models, s.detected, env, gripper_only(), nullptr, lowest_first).target, 1);
  const Ranker broken = [](const auto&, const auto&) { return std::vector<int>{0, 0}; };
  try {
    (void)plan_pick(s.models, s.detected, env, gripper_only(), nullptr, broken);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "planning: the ranker returned index 0 twice or out of range (2 detected objects)");
  }
  EXPECT_EQ(rank_highest_first(s.models, s.detected), (std::vector<int>{0, 1}));
}

TEST(PlanPick, BadInputsThrow) {
  Fig16 s;
  std::vector<DetectedObject> bad = s.detected;
  bad[1].model = 3;
  const Environment env = build_environment(s.models, s.detected, {}, Condition::kDetected, BinParams{});
  try {
    (void)plan_pick(s.models, bad, env, gripper_only(), nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "planning: detected object 1 has model index 3 (1 models)");
  }
  try {
    (void)build_environment(s.models, bad, {}, Condition::kDetected, BinParams{});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "detected object 1: model index 3 is out of range (1 models)");
  }
  PlanningParams p = gripper_only();
  p.sample_step = 0.0;
  EXPECT_THROW((void)plan_pick(s.models, s.detected, env, p, nullptr), InputError);
}

// ---- with the project's arm ----

class PlanPickArm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { arm_ = new RobotModel(load_project_arm(BINPICK_SOURCE_DIR)); }
  static void TearDownTestSuite() { delete arm_; }
  static RobotModel* arm_;
};
RobotModel* PlanPickArm::arm_ = nullptr;

TEST_F(PlanPickArm, Fig16WithArmPicksObject2WithContinuousJointPath) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  PlanningParams p;
  const PickPlan plan = plan_pick(s.models, s.detected, env, p, arm_);
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.target, 1);
  ASSERT_FALSE(plan.approach.empty());
  ASSERT_FALSE(plan.lift.empty());
  const Pose X_FG = flange_to_gripper(p.gripper);
  RobotModel arm = *arm_;
  arm.X_FG = X_FG;
  const std::vector<double>* previous = nullptr;
  for (const Waypoint& w : plan.approach) {
    ASSERT_EQ(w.q.size(), 6u);
    EXPECT_TRUE(within_limits(arm, w.q));
    const Pose X_WG = p.X_WRobotBase * gripper_pose(arm, w.q);
    EXPECT_LT((X_WG.translation() - w.X_WG.translation()).norm(), 1e-4);
    EXPECT_LT(rotation_angle_between(X_WG.linear(), w.X_WG.linear()), 1e-4);
    EXPECT_EQ(w.arm_boxes_W.size(), 7u);
    if (previous) {
      for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(w.q[i] - (*previous)[i]), 0.3);
    }
    previous = &w.q;
  }
}

TEST_F(PlanPickArm, UnreachableBinIsNoSafePickWithNoIkReasons) {
  Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{});
  PlanningParams p;
  p.X_WRobotBase = at(3.0, 0.0, 0.0);
  p.approach_rotations = 0;
  const PickPlan plan = plan_pick(s.models, s.detected, env, p, arm_);
  EXPECT_FALSE(plan.found);
  ASSERT_EQ(plan.rejected.size(), 4u);  // 2 candidates x 2 wrist turns
  for (const Rejection& r : plan.rejected) {
    EXPECT_EQ(r.reason, "no-ik");
    EXPECT_EQ(r.part, "arm");
  }
}

TEST_F(PlanPickArm, ArmLinkHittingATallObstacleIsReported) {
  Fig16 s;
  std::vector<DetectedObject> only{s.detected[1]};
  Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
  // A tall post between the robot (y = -0.45) and the target, clear of the gripper's own path.
  EnvironmentBox post;
  post.box_W.X_AB = at(-0.10, -0.22, 0.35);
  post.box_W.half_extents = Eigen::Vector3d(0.15, 0.02, 0.35);
  post.kind = BoxKind::kUncertain;
  post.source = 4;
  env.boxes.push_back(post);
  PlanningParams p;
  p.arm = false;
  ASSERT_TRUE(plan_pick(s.models, only, env, p, arm_).found);
  p.arm = true;
  const PickPlan plan = plan_pick(s.models, only, env, p, arm_);
  EXPECT_FALSE(plan.found);
  ASSERT_FALSE(plan.rejected.empty());
  EXPECT_EQ(plan.rejected[0].reason, "collision");
  EXPECT_EQ(plan.rejected[0].part.rfind("link_", 0), 0u) << plan.rejected[0].part;
  EXPECT_EQ(plan.rejected[0].hit_source, 4);
}

}  // namespace
}  // namespace binpick::planning

namespace binpick::planning {
namespace {

TEST(PlanPickLift, ObstacleAboveTheApproachStartIsHitWhileLifting) {
  testing::Fig16 s;
  std::vector<DetectedObject> only{s.detected[1]};
  Environment env = build_environment(s.models, only, {}, Condition::kDetected, BinParams{});
  EnvironmentBox high;
  high.box_W.X_AB = testing::at(-0.10, 0.0, 0.40);  // above the approach start (G at 0.27)
  high.box_W.half_extents = Eigen::Vector3d(0.02, 0.02, 0.005);
  high.kind = BoxKind::kUncertain;
  env.boxes.push_back(high);
  PlanningParams p;
  p.arm = false;
  p.approach_rotations = 0;  // one line, so that the box cannot be avoided by leaning
  EXPECT_TRUE(plan_pick(s.models, only, env, p, nullptr).found);
  p.lift_height = 0.50;
  const PickPlan plan = plan_pick(s.models, only, env, p, nullptr);
  EXPECT_FALSE(plan.found);
  ASSERT_EQ(plan.rejected.size(), 1u);
  EXPECT_EQ(plan.rejected[0].part, "palm");
  // Palm top (0.095 m behind G with the default gripper) meets the box bottom at 0.395: G at 0.30,
  // s = 0.28 of 0.5.
  EXPECT_NEAR(plan.rejected[0].at_fraction, 1.0 + 0.28 / 0.5, 1e-9);
}

}  // namespace
}  // namespace binpick::planning

namespace binpick::planning {
namespace {

// The closed loop needs the project's arm to reach the whole bin from its default mount (the
// palm, 0.12 m along the jaw axis, keeps 1 cm from the walls at y = ±0.08).
TEST(PlanPickArmWorkspace, ProjectArmPicksAtEveryCornerAndTheCentre) {
  const RobotModel arm = load_project_arm(BINPICK_SOURCE_DIR);
  const std::vector<ObjectModel> models{testing::block_model()};
  for (double yaw : {0.0, M_PI / 2}) {
    for (const auto& xy : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.13, 0.08), Eigen::Vector2d(-0.13, 0.08),
                           Eigen::Vector2d(0.13, -0.08), Eigen::Vector2d(-0.13, -0.08)}) {
      std::vector<DetectedObject> one(1);
      one[0].X_WO = testing::at(xy.x(), xy.y(), 0.02, yaw);
      const Environment env = build_environment(models, one, {}, Condition::kDetected, BinParams{});
      const PickPlan plan = plan_pick(models, one, env, PlanningParams{}, &arm);
      EXPECT_TRUE(plan.found) << xy.transpose() << " yaw " << yaw << ": "
                              << (plan.rejected.empty() ? "" : plan.rejected[0].reason + " " + plan.rejected[0].detail);
    }
  }
}

TEST(PlanPickArmWorkspace, SameInputSamePlan) {
  const RobotModel arm = load_project_arm(BINPICK_SOURCE_DIR);
  testing::Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  const PickPlan a = plan_pick(s.models, s.detected, env, PlanningParams{}, &arm);
  const PickPlan b = plan_pick(s.models, s.detected, env, PlanningParams{}, &arm);
  ASSERT_EQ(a.approach.size(), b.approach.size());
  for (std::size_t i = 0; i < a.approach.size(); ++i) EXPECT_EQ(a.approach[i].q, b.approach[i].q);
  EXPECT_EQ(a.rejected.size(), b.rejected.size());
}

}  // namespace
}  // namespace binpick::planning
