// The resettle after a removal from a settled pile: only what depended on the removed body moves,
// and a pile nothing changed is not stepped again.
#include "binpick/sim/world.hpp"

#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::sim {
namespace {

using sim_test::make_box_model;
using sim_test::make_scene;

Pose at(double x, double y, double z) {
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// Box 0 on the floor, box 1 on top of it, box 2 alone in the far corner (boxes 30 mm high).
World stack_and_loner() {
  World w(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  w.add_object(0, at(-0.12, -0.08, 0.0155));
  w.add_object(0, at(-0.115, -0.08, 0.047));
  // Far enough that box 1 falling is no threat to it (broadphase boxes are fattened by 5 cm).
  w.add_object(0, at(0.14, 0.10, 0.0155));
  EXPECT_TRUE(w.settle().settled);
  return w;
}

bool same_pose(const Pose& a, const Pose& b) { return a.matrix() == b.matrix(); }

TEST(PhysResettle, SettledPileIsNotSteppedAgain) {
  World w = stack_and_loner();
  const auto before = w.ground_truth();
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(r.steps, 0);
  const auto after = w.ground_truth();
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_TRUE(same_pose(before[i].X_WO, after[i].X_WO)) << i;
}

TEST(PhysResettle, RemovingTheSupportLetsTheUpperBodyFallAndLeavesTheRest) {
  World w = stack_and_loner();
  const auto before = w.ground_truth();
  ASSERT_GT(before[1].X_WO.translation().z(), 0.04);
  w.remove(0);
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  EXPECT_GT(r.steps, 0);
  const auto after = w.ground_truth();
  // Box 1 fell the 30 mm onto the floor; box 2 touched neither and was not simulated.
  EXPECT_NEAR(after[1].X_WO.translation().z(), 0.015, 0.002);
  EXPECT_TRUE(same_pose(before[2].X_WO, after[2].X_WO));
}

TEST(PhysResettle, RemovingTheTopBodyKeepsThePileInPlace) {
  World w = stack_and_loner();
  const auto before = w.ground_truth();
  w.remove(1);
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  const auto after = w.ground_truth();
  EXPECT_LT((after[0].X_WO.translation() - before[0].X_WO.translation()).norm(), 0.0005);
  EXPECT_TRUE(same_pose(before[2].X_WO, after[2].X_WO));
  // Removing the loner, which touched only the bin: nothing is left to simulate.
  w.remove(2);
  EXPECT_EQ(w.settle().steps, 0);
}

TEST(PhysResettle, ShakeAfterASettleSimulatesEveryBody) {
  World w = stack_and_loner();
  const auto before = w.ground_truth();
  Rng rng = make_rng(7, 0, "shake");
  const SettleReport r = w.shake(rng, 0.3);
  EXPECT_TRUE(r.settled);
  EXPECT_GT(r.steps, 0);
  const auto after = w.ground_truth();
  // The loner slid too: it was not left frozen from the settle before.
  EXPECT_GT((after[2].X_WO.translation() - before[2].X_WO.translation()).norm(), 0.001);
}

}  // namespace
}  // namespace binpick::sim
