// Physical pick execution: jaws that close, the grip's friction limit against the analytic slip
// limit, and the outcomes the lift produces (success, slipped, entangled, carried-part collision).
#include "binpick/core/model_io.hpp"
#include "binpick/core/source_paths.hpp"
#include "binpick/sim/world.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace binpick::sim {
namespace {

using sim_test::make_box_model;
using sim_test::make_scene;
using sim_test::top_down_gripper;
using sim_test::top_down_plan;

constexpr double kG = 9.81;

Scene one_object_scene() { return make_scene(1, LayoutKind::kExplicit); }

Eigen::Vector3d centre_of(const World& w, int id) { return w.ground_truth()[static_cast<std::size_t>(id)].X_WO.translation(); }

/// A box resting on the floor, gripped across y at its centre and lifted straight up.
PickOutcome lift_box(double mass, const GripperModel& gripper, const ExecutionParams& params) {
  World w(one_object_scene(), {make_box_model({0.03, 0.02, 0.015}, mass)});
  const int id = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  EXPECT_TRUE(w.settle().settled);
  return w.execute_pick(top_down_plan(centre_of(w, id), 0.06), gripper, params);
}

/// The smallest grip force that lifts the box (bisection over the outcome, 1 % of the bracket).
double critical_grip_force(double mass, double mu, double acceleration) {
  GripperModel gripper;
  gripper.finger_friction = mu;
  ExecutionParams params;
  params.lift_acceleration = acceleration;
  const double analytic = mass * (kG + acceleration) / (2.0 * mu);
  double lo = 0.5 * analytic, hi = 2.0 * analytic;
  while (hi - lo > 0.01 * analytic) {
    gripper.grip_force = 0.5 * (lo + hi);
    const PickOutcome out = lift_box(mass, gripper, params);
    EXPECT_TRUE(out.kind == PickOutcome::kSuccess || out.kind == PickOutcome::kSlipped) << out.detail;
    (out.kind == PickOutcome::kSuccess ? hi : lo) = gripper.grip_force;
  }
  return 0.5 * (lo + hi);
}

TEST(PhysicalPick, GripHoldsUpToTheAnalyticSlipLimit) {
  // Two pads pressed with F hold at most 2 mu F along them: the part slips while the hand
  // accelerates upwards when m (g + a) > 2 mu F.
  for (const auto& [mass, mu, accel] : {std::tuple{0.5, 0.5, 4.0}, std::tuple{2.0, 0.8, 2.0}}) {
    const double analytic = mass * (kG + accel) / (2.0 * mu);
    const double found = critical_grip_force(mass, mu, accel);
    EXPECT_NEAR(found / analytic, 1.0, 0.1) << "mass " << mass << " kg, mu " << mu << ", a " << accel << " m/s^2";
  }
  // Below the limit it slips as the lift starts (while accelerating), above it the box comes out.
  GripperModel weak;
  weak.finger_friction = 0.5;
  weak.grip_force = 0.9 * 0.5 * (kG + 4.0) / (2.0 * 0.5);
  ExecutionParams params;
  params.lift_acceleration = 4.0;
  const PickOutcome slipped = lift_box(0.5, weak, params);
  ASSERT_EQ(slipped.kind, PickOutcome::kSlipped) << slipped.detail;
  EXPECT_EQ(slipped.slip_phase, "lift");
  const double ramp = params.lift_speed * params.lift_speed / (2.0 * params.lift_acceleration);
  EXPECT_LT(slipped.slip_height, ramp);
  EXPECT_EQ(slipped.grasped, 0);
  EXPECT_TRUE(slipped.carried_out.empty());
}

TEST(PhysicalPick, LoneCastingIsPickedAndReleasedOutsideTheBin) {
  const ObjectModel casting = load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml");
  World w(one_object_scene(), {casting});
  // Lying on its side (cylinder axis x horizontal), dropped from 2 cm and settled.
  const int id = w.add_object(0, pose_from_xyz_rpy({0.02, -0.03, 0.08}, {M_PI / 2, 0, 0.3}));
  ASSERT_TRUE(w.settle().settled);
  const Pose X_WO = w.ground_truth()[static_cast<std::size_t>(id)].X_WO;
  const GraspPoint& g = casting.grasps.front();
  const Eigen::Vector3d c = X_WO * g.center_O();
  Eigen::Vector3d jaw = X_WO.linear() * g.jaw_axis_O();
  ASSERT_LT(std::abs(jaw.z()), 0.2) << "the casting should rest with its grasp axis level";
  jaw.z() = 0;
  jaw.normalize();
  PickPlan plan = top_down_plan(c, g.jaw_opening, 0.3);
  const auto aim = [&](Waypoint& wp) {
    wp.X_WG.linear().col(1) = jaw;
    wp.X_WG.linear().col(0) = jaw.cross(Eigen::Vector3d(0, 0, -1));
  };
  for (auto& wp : plan.approach) aim(wp);
  for (auto& wp : plan.lift) aim(wp);
  const PickOutcome out = w.execute_pick(plan, GripperModel{}, ExecutionParams{});
  EXPECT_EQ(out.kind, PickOutcome::kSuccess) << out.detail;
  EXPECT_EQ(out.grasped, id);
  EXPECT_EQ(out.finger_touch[0], id);
  EXPECT_EQ(out.finger_touch[1], id);
  // The fingers stopped on the end faces, 70 mm apart.
  EXPECT_NEAR(out.closed_opening, 0.07, 0.002);
  EXPECT_EQ(out.carried_out, std::vector<int>{id});
  EXPECT_TRUE(w.in_bin().empty());
  EXPECT_GT(w.ground_truth()[static_cast<std::size_t>(id)].X_WO.translation().z(), w.scene().bin.inner_size.z());
}

TEST(PhysicalPick, HeavyPartGraspedFarFromItsCentreOfMassSlips) {
  // A 3 kg bar: at its centre the grip holds it; 9 cm out the weight's torque about the jaw axis
  // (m g d = 2.6 N m) is far beyond what the pads' patches hold against twisting.
  const ObjectModel bar = make_box_model({0.12, 0.02, 0.015}, 3.0);
  const auto pick_at = [&](double x_offset) {
    World w(one_object_scene(), {bar});
    const int id = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
    EXPECT_TRUE(w.settle().settled);
    return w.execute_pick(top_down_plan(centre_of(w, id) + Eigen::Vector3d(x_offset, 0, 0), 0.06), GripperModel{},
                          ExecutionParams{});
  };
  const PickOutcome centred = pick_at(0.0);
  EXPECT_EQ(centred.kind, PickOutcome::kSuccess) << centred.detail;
  const PickOutcome far = pick_at(0.09);
  EXPECT_EQ(far.kind, PickOutcome::kSlipped) << far.detail;
  EXPECT_EQ(far.slip_phase, "lift");
  EXPECT_EQ(far.grasped, 0);
}

TEST(PhysicalPick, HookedFramesComeUpTogether) {
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  scene.objects = {ObjectSpec{"frame.yaml", 1}, ObjectSpec{"hook.yaml", 1}};
  scene.drop.placed = {PlacedObject{0, Pose::Identity()}, PlacedObject{1, Pose::Identity()}};
  World w(scene, sim_test::make_hooked_frames());
  Rng rng(1);
  ASSERT_TRUE(w.populate(rng).settled);
  const int frame = 0, hook = 1;
  const Pose X_WO = w.ground_truth()[hook].X_WO;
  const GraspPoint& g = w.models()[1].grasps.front();
  const PickOutcome out =
      w.execute_pick(top_down_plan(X_WO * g.center_O(), g.jaw_opening, 0.3), GripperModel{}, ExecutionParams{});
  EXPECT_EQ(out.kind, PickOutcome::kEntangled) << out.detail;
  EXPECT_EQ(out.grasped, hook);
  EXPECT_EQ(out.entangled, std::vector<int>{frame});
  // Both came out above the rim together.
  EXPECT_EQ(out.carried_out, (std::vector<int>{hook, frame}));
  EXPECT_TRUE(w.in_bin().empty());
}

TEST(PhysicalPick, LiftDraggingThePartThroughTheWallIsACarriedPartCollisionWithTheBin) {
  // A 100 mm bar 10 mm from the +x wall (inner face at x = 0.2); the hand rises 2 cm, then moves
  // towards the wall: the bar's end, 40 mm ahead of the fingers and 25 mm ahead of the palm, strikes it.
  World w(one_object_scene(), {make_box_model({0.05, 0.02, 0.015}, 0.3)});
  const int id = w.add_object(0, pose_from_xyz_rpy({0.14, 0, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const Eigen::Vector3d c = centre_of(w, id);
  PickPlan plan = top_down_plan(c, 0.06, 0.02);
  for (int k = 1; k <= 10; ++k)
    plan.lift.push_back(Waypoint{top_down_gripper(c + Eigen::Vector3d(0.006 * k, 0, 0.02 + 0.01 * k)), {}, {}});
  const PickOutcome out = w.execute_pick(plan, GripperModel{}, ExecutionParams{});
  EXPECT_EQ(out.kind, PickOutcome::kCarriedCollision) << out.detail;
  EXPECT_TRUE(out.hit_bin);
  EXPECT_EQ(out.hit_object, -1);
  EXPECT_EQ(out.hit_part, "carried");
  EXPECT_EQ(out.grasped, id);
  EXPECT_GT(out.at_fraction, 1.0);
  // The arm stopped and let go inside the bin.
  EXPECT_TRUE(out.carried_out.empty());
  EXPECT_EQ(w.in_bin(), std::vector<int>{id});
}

TEST(PhysicalPick, FingersClosingOnNothingOrOnOneSideAreAGraspMiss) {
  World w(one_object_scene(), {make_box_model()});
  const int id = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const Eigen::Vector3d c = centre_of(w, id);
  // 10 cm beside the box: both fingers close to the centre.
  const PickOutcome empty =
      w.execute_pick(top_down_plan(c + Eigen::Vector3d(0.1, 0, 0), 0.06), GripperModel{}, ExecutionParams{});
  EXPECT_EQ(empty.kind, PickOutcome::kGraspMiss) << empty.detail;
  EXPECT_EQ(empty.finger_touch[0], -1);
  EXPECT_EQ(empty.finger_touch[1], -1);
  EXPECT_NEAR(empty.closed_opening, 0.0, 1e-12);
  // Box entirely on the -y side of the grasp centre (its faces at y = -0.045 and -0.005 there):
  // the -y finger stops on it, the +y finger reaches the centre.
  const PickOutcome one = w.execute_pick(top_down_plan(c + Eigen::Vector3d(0, 0.025, 0), 0.1), GripperModel{}, ExecutionParams{});
  EXPECT_EQ(one.kind, PickOutcome::kGraspMiss) << one.detail;
  EXPECT_EQ(one.finger_touch[0], id);
  EXPECT_EQ(one.finger_touch[1], -1);
  EXPECT_EQ(w.in_bin(), std::vector<int>{id});
}

TEST(PhysicalPick, PartBetweenTheFingersIsNoApproachCollisionButOneUnderAFingertipIs) {
  World w(one_object_scene(), {make_box_model()});
  const int id = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const Eigen::Vector3d c = centre_of(w, id);
  // 2 mm off along the jaw with 1 mm of clearance per side: the +y finger's inner face comes down
  // 1 mm into the box's side; the closing pushes it, and the pick succeeds.
  const PickOutcome pushed =
      w.execute_pick(top_down_plan(c + Eigen::Vector3d(0, -0.002, 0), 0.042), GripperModel{}, ExecutionParams{});
  EXPECT_EQ(pushed.kind, PickOutcome::kSuccess) << pushed.detail;
  // Jaws narrower than the box: the fingertips land on its top.
  World w2(one_object_scene(), {make_box_model()});
  const int id2 = w2.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w2.settle().settled);
  const PickOutcome landed = w2.execute_pick(top_down_plan(centre_of(w2, id2), 0.035), GripperModel{}, ExecutionParams{});
  EXPECT_EQ(landed.kind, PickOutcome::kCollision) << landed.detail;
  EXPECT_EQ(landed.hit_object, id2);
  EXPECT_EQ(landed.hit_part, "finger");
  EXPECT_LT(landed.at_fraction, 1.0);
}

TEST(PhysicalPick, NeighboursDisturbedByAPickAreReported) {
  // A box bridging the target and a support falls when the target comes out; one far away stays.
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  World w(scene, {make_box_model()});
  const int target = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  const int support = w.add_object(0, pose_from_xyz_rpy({0.09, 0, 0.0155}, {0, 0, 0}));
  const int bridge = w.add_object(0, pose_from_xyz_rpy({0.045, 0, 0.0465}, {0, 0, 0}));
  const int far = w.add_object(0, pose_from_xyz_rpy({-0.12, 0.08, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const PickOutcome out = w.execute_pick(top_down_plan(centre_of(w, target), 0.06), GripperModel{}, ExecutionParams{});
  ASSERT_EQ(out.grasped, target) << out.detail;
  EXPECT_NE(std::find(out.disturbed.begin(), out.disturbed.end(), bridge), out.disturbed.end()) << out.detail;
  EXPECT_EQ(std::find(out.disturbed.begin(), out.disturbed.end(), far), out.disturbed.end());
  EXPECT_EQ(std::find(out.disturbed.begin(), out.disturbed.end(), target), out.disturbed.end());
  (void)support;
}

TEST(PhysicalPick, ABodyThePickPassesWithoutMovingItIsNotResettled) {
  // A box 3 mm beside the target: within the held part's reach while it rises past (so simulated),
  // never pushed. Still where it rested once the target is above it, it is held fixed again, and
  // the resettle after the pick has nothing to simulate.
  World w(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  const int target = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  const int beside = w.add_object(0, pose_from_xyz_rpy({0.063, 0, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const Pose before = w.ground_truth()[static_cast<std::size_t>(beside)].X_WO;
  const PickOutcome out = w.execute_pick(top_down_plan(centre_of(w, target), 0.06), GripperModel{}, ExecutionParams{});
  ASSERT_EQ(out.kind, PickOutcome::kSuccess) << out.detail;
  EXPECT_TRUE(out.resettle.settled);
  EXPECT_EQ(out.resettle.steps, 0);
  EXPECT_TRUE(out.disturbed.empty());
  const Pose after = w.ground_truth()[static_cast<std::size_t>(beside)].X_WO;
  EXPECT_LT((after.translation() - before.translation()).norm(), 2e-4);
  // The same box leaning on the target is carried off its support: the resettle lets it fall.
  World lean(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  const int held = lean.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  const int on_top = lean.add_object(0, pose_from_xyz_rpy({0.045, 0, 0.0465}, {0, 0, 0}));
  ASSERT_TRUE(lean.settle().settled);
  const PickOutcome carried = lean.execute_pick(top_down_plan(centre_of(lean, held), 0.06), GripperModel{}, ExecutionParams{});
  ASSERT_EQ(carried.grasped, held) << carried.detail;
  EXPECT_GT(carried.resettle.steps, 0);
  EXPECT_TRUE(carried.resettle.settled);
  EXPECT_LT(centre_of(lean, on_top).z(), 0.03) << "the box resting on the target should have dropped to the floor";
}

/// The plan level_grasp_plan makes for a world's ground truth.
PickPlan level_plan(const World& w, double lift = 0.25) {
  std::vector<Pose> poses;
  std::vector<int> models;
  for (const auto& s : w.ground_truth()) {
    if (!s.in_bin) continue;
    poses.push_back(s.X_WO);
    models.push_back(s.model);
  }
  return sim_test::level_grasp_plan(w.models(), poses, models, lift);
}

TEST(PhysicalPick, SamePileSamePickBitForBit) {
  const auto run = [](std::uint64_t seed) {
    World w(make_scene(12), {sim_test::make_casting_model()});
    Rng rng = make_rng(seed, 0, "drop");
    w.populate(rng);
    const PickPlan plan = level_plan(w);
    EXPECT_TRUE(plan.found);
    const PickOutcome out = w.execute_pick(plan, GripperModel{}, ExecutionParams{});
    return std::make_pair(out, w.ground_truth());
  };
  // The first pile whose pick gets past the approach: the world then stepped with the hand in it
  // through the closing and the lift.
  std::uint64_t seed = 1;
  for (; seed <= 10 && run(seed).first.grasped < 0; ++seed) {
  }
  ASSERT_LE(seed, 10u) << "no pile of seeds 1-10 gave a pick that closed on a part";
  const auto [a, gt_a] = run(seed);
  const auto [b, gt_b] = run(seed);
  EXPECT_GE(a.grasped, 0) << a.detail;
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.detail, b.detail);
  EXPECT_EQ(a.disturbed, b.disturbed);
  EXPECT_EQ(a.resettle.steps, b.resettle.steps);
  ASSERT_EQ(gt_a.size(), gt_b.size());
  for (std::size_t i = 0; i < gt_a.size(); ++i)
    for (int k = 0; k < 16; ++k) EXPECT_EQ(gt_a[i].X_WO.matrix().data()[k], gt_b[i].X_WO.matrix().data()[k]) << "object " << i;
}

}  // namespace
}  // namespace binpick::sim
