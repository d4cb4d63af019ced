#include "binpick/sim/world.hpp"

#include "binpick/core/error.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace binpick::sim {
namespace {

using sim_test::make_box_model;
using sim_test::make_casting_model;
using sim_test::make_scene;

std::string world_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

TEST(WorldInput, ZeroAndNegativeCountsAreRejected) {
  for (int count : {0, -3}) {
    Scene scene = make_scene(count);
    EXPECT_EQ(world_error_of([&] { World w(scene, {make_box_model()}); }),
              "scene 'sim-test': key 'objects[0].count' = " + std::to_string(count) + ": expected >= 1");
  }
}

TEST(WorldInput, ModelCountMustMatchSpecs) {
  Scene scene = make_scene(2);
  EXPECT_NE(world_error_of([&] { World w(scene, std::vector<ObjectModel>{}); }).find("expected one model per spec"), std::string::npos);
}

TEST(WorldInput, NonFinitePlacedPoseIsRejected) {
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  PlacedObject p;
  p.X_WO.translation() = Eigen::Vector3d(0, std::nan(""), 0.1);
  scene.drop.placed = {PlacedObject{}, p};
  const std::string message = world_error_of([&] { World w(scene, {make_box_model()}); });
  EXPECT_NE(message.find("key 'drop.placed[1].pose'"), std::string::npos) << message;
  EXPECT_NE(message.find("expected a finite rigid pose"), std::string::npos) << message;
}

TEST(WorldInput, PlacedSpecOutOfRangeIsRejected) {
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  scene.drop.placed = {PlacedObject{3, Pose::Identity()}};
  EXPECT_NE(world_error_of([&] { World w(scene, {make_box_model()}); }).find("key 'drop.placed[0].spec' = 3"), std::string::npos);
}

TEST(WorldInput, ModelWithoutPartsAndDecompositionOff) {
  Scene scene = make_scene(1);
  scene.drop.decompose = false;
  ObjectModel m = make_box_model();
  m.convex_parts.clear();
  EXPECT_NE(world_error_of([&] { World w(scene, {m}); }).find("model 'test_box': no convex_parts and drop.decompose is off"),
            std::string::npos);
}

TEST(WorldInput, DecompositionBuildsPartsWhenEnabled) {
  Scene scene = make_scene(1);
  ObjectModel m = make_box_model();
  m.convex_parts.clear();
  World w(scene, {m});
  Rng rng(7);
  const SettleReport r = w.populate(rng);
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(w.in_bin().size(), 1u);
}

TEST(WorldInput, BinTooSmallForTheObjects) {
  Scene scene = make_scene(200);
  scene.bin.inner_size = {0.15, 0.15, 0.1};
  World w(scene, {make_box_model()});
  Rng rng(1);
  const std::string message = world_error_of([&] { w.populate(rng); });
  EXPECT_NE(message.find("200 objects of total volume"), std::string::npos) << message;
  EXPECT_NE(message.find("expected at most half the bin volume"), std::string::npos) << message;
}

TEST(WorldInput, BadDropParameters) {
  Scene scene = make_scene(1);
  scene.drop.time_step = 0.0;
  EXPECT_NE(world_error_of([&] { World w(scene, {make_box_model()}); }).find("key 'drop.time_step'"), std::string::npos);
  scene = make_scene(1);
  scene.bin.inner_size.x() = -0.1;
  EXPECT_NE(world_error_of([&] { World w(scene, {make_box_model()}); }).find("key 'bin.inner_size[0]'"), std::string::npos);
}

TEST(WorldInput, PopulateTwiceIsRejected) {
  World w(make_scene(1), {make_box_model()});
  Rng rng(1);
  w.populate(rng);
  EXPECT_NE(world_error_of([&] { w.populate(rng); }).find("populate called twice"), std::string::npos);
}

TEST(World, HeapDropIsBitForBitDeterministic) {
  const Scene scene = make_scene(20);
  const auto run = [&] {
    World w(scene, {make_casting_model()});
    Rng rng = make_rng(42, 3, "drop");
    const SettleReport r = w.populate(rng);
    return std::make_pair(r, w.ground_truth());
  };
  const auto [r1, a] = run();
  const auto [r2, b] = run();
  EXPECT_EQ(r1.steps, r2.steps);
  ASSERT_EQ(a.size(), 20u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].in_bin, b[i].in_bin);
    for (int k = 0; k < 16; ++k) EXPECT_EQ(a[i].X_WO.matrix().data()[k], b[i].X_WO.matrix().data()[k]) << "object " << i;
  }
  // A different seed gives a different pile.
  World w(scene, {make_casting_model()});
  Rng other = make_rng(43, 3, "drop");
  w.populate(other);
  EXPECT_GT((w.ground_truth()[0].X_WO.translation() - a[0].X_WO.translation()).norm(), 1e-4);
}

TEST(World, HeapSettlesInsideTheBin) {
  Scene scene = make_scene(20);
  World w(scene, {make_casting_model()});
  Rng rng(3);
  const SettleReport r = w.populate(rng);
  // Known weakness: some seeds keep an occasional contact kick past max_time (then settled is
  // false and the report says so); this seed settles.
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.still_moving.empty());
  EXPECT_EQ(r.overflow, 0);
  EXPECT_LT(r.settle_time, scene.drop.max_time + 3.0);
  const auto gt = w.ground_truth();
  int inside = 0;
  for (const auto& s : gt) {
    if (!s.in_bin) continue;
    ++inside;
    EXPECT_LT(std::abs(s.X_WO.translation().x()), 0.2);
    EXPECT_LT(std::abs(s.X_WO.translation().y()), 0.15);
    EXPECT_GT(s.X_WO.translation().z(), -0.005);
    EXPECT_LT(s.X_WO.translation().z(), 0.15);
  }
  EXPECT_EQ(inside + static_cast<int>(r.left_bin.size()), 20);
  EXPECT_GE(inside, 18);
}

TEST(World, HeapRestsOnItselfWithoutInterpenetrating) {
  World w(make_scene(20), {make_casting_model()});
  Rng rng = make_rng(1, 0, "drop");
  const SettleReport r = w.populate(rng);
  ASSERT_TRUE(r.settled);
  // A heap, not a layer: some objects rest on others.
  EXPECT_GE(w.support_graph().size(), 3u);
  // Resting contacts sink at most the solver's slop (0.5 mm) plus a little.
  const ContactStats stats = w.contact_stats();
  EXPECT_GT(stats.object_pairs, 0);
  EXPECT_LT(stats.max_penetration, 0.0015);
  EXPECT_LT(stats.max_bin_penetration, 0.0015);
  // The cylinder's hull (the shrink welds split vertices back); base and rib are box shapes.
  EXPECT_EQ(w.hull_vertex_count(0), 40);
  EXPECT_EQ(w.primitive_part_count(0), 2);
}

TEST(World, FiftyCastingsSettleWithinMaxTime) {
  const Scene scene = make_scene(50);
  World w(scene, {make_casting_model()});
  Rng rng = make_rng(1, 0, "drop");
  const SettleReport r = w.populate(rng);
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.still_moving.empty());
  EXPECT_LE(r.settle_time, scene.drop.max_time + 1.0);  // + the waves' fall before the final settle
  EXPECT_EQ(w.in_bin().size() + r.left_bin.size(), 50u);
  EXPECT_LT(w.contact_stats().max_penetration, 0.003);
}

TEST(World, HundredObjectsDropInWavesAndSettleOrReportTheMoving) {
  Scene scene = make_scene(100);
  scene.drop.max_time = 2.0;  // short: either settled or the movers are reported
  World w(scene, {make_box_model({0.02, 0.015, 0.01}, 0.05)});
  Rng rng = make_rng(1, 0, "drop");
  const SettleReport r = w.populate(rng);
  EXPECT_EQ(r.overflow, 0);
  EXPECT_EQ(w.in_bin().size() + r.left_bin.size(), 100u);
  EXPECT_EQ(r.settled, r.still_moving.empty());
  for (int id : r.still_moving) {
    EXPECT_GE(id, 0);
    EXPECT_LT(id, 100);
  }
  const double top = w.ground_truth()[99].X_WO.translation().z();
  EXPECT_LT(top, scene.bin.inner_size.z());  // the last wave landed in the bin
}

TEST(World, SpawnLayerOnThePileStacksInsteadOfWaitingPerObject) {
  // Drop height 0: the spawn layer is the floor, which the first objects never leave. The rest of
  // the wave must stack above them after one wait, not wait a second per object.
  Scene scene = make_scene(30);
  scene.drop.drop_height = 0.0;
  World w(scene, {make_box_model()});
  Rng rng = make_rng(1, 0, "drop");
  const SettleReport r = w.populate(rng);
  EXPECT_EQ(r.overflow, 0);
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(w.in_bin().size() + r.left_bin.size(), 30u);
  EXPECT_LT(r.settle_time, 5.0);
}

TEST(World, SingleBoxSettlesOnTheFloor) {
  World w(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  const int id = w.add_object(0, pose_from_xyz_rpy({0.02, 0.01, 0.1}, {0, 0, 0.3}));
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  // Fall of 8.5 cm takes ~0.13 s; then the window.
  EXPECT_GT(r.settle_time, 0.13 + 0.25 - 1e-9);
  EXPECT_LT(r.settle_time, 2.0);
  const Pose X = w.ground_truth()[static_cast<std::size_t>(id)].X_WO;
  EXPECT_NEAR(X.translation().z(), 0.015, 0.0015);
  EXPECT_NEAR(X.translation().x(), 0.02, 0.01);  // it may skid a little on landing
  EXPECT_NEAR(X.linear()(2, 2), 1.0, 1e-3);
}

TEST(World, SettleReportsBodiesStillMovingAtTheLimit) {
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  scene.drop.max_time = 0.1;
  World w(scene, {make_box_model()});
  const int id = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.15}, {0.4, 0.2, 0}));
  const SettleReport r = w.settle();
  EXPECT_FALSE(r.settled);
  ASSERT_EQ(r.still_moving.size(), 1u);
  EXPECT_EQ(r.still_moving[0], id);
  EXPECT_EQ(r.steps, static_cast<int>(std::ceil(0.1 / scene.drop.time_step)));
}

TEST(World, ObjectDroppedOutsideTheBinIsRemovedAndReported) {
  World w(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  const int inside = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.05}, {0, 0, 0}));
  const int outside = w.add_object(0, pose_from_xyz_rpy({0.35, 0, 0.05}, {0, 0, 0}));
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  ASSERT_EQ(r.left_bin.size(), 1u);
  EXPECT_EQ(r.left_bin[0], outside);
  const auto gt = w.ground_truth();
  EXPECT_TRUE(gt[static_cast<std::size_t>(inside)].in_bin);
  EXPECT_FALSE(gt[static_cast<std::size_t>(outside)].in_bin);
  EXPECT_EQ(w.in_bin(), std::vector<int>{inside});
}

TEST(World, QuietBodyIsHeldOnlyUntilSomethingHitsIt) {
  // A light box rests on the floor (quiet after one window, then held fixed); a heavy box dropped
  // from 0.5 m lands on its edge after 0.3 s and must knock it: a body held fixed would not move.
  Scene scene = make_scene(1, LayoutKind::kExplicit);
  scene.objects = {ObjectSpec{"light.yaml", 1}, ObjectSpec{"heavy.yaml", 1}};
  World w(scene, {make_box_model({0.03, 0.02, 0.015}, 0.05), make_box_model({0.03, 0.02, 0.015}, 1.0)});
  const Pose start = pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0});
  const int light = w.add_object(0, start);
  w.add_object(1, pose_from_xyz_rpy({0.04, 0, 0.5}, {0.3, 0.2, 0}));
  const SettleReport r = w.settle();
  EXPECT_TRUE(r.settled);
  EXPECT_GT(r.settle_time, 0.3 + 0.25);
  const Pose end = w.ground_truth()[static_cast<std::size_t>(light)].X_WO;
  const double angle = Eigen::AngleAxisd(start.linear().transpose() * end.linear()).angle();
  EXPECT_TRUE((end.translation() - start.translation()).norm() > 0.002 || angle > 0.05)
      << "the light box did not move: " << binpick::to_string(end);
}

TEST(World, SupportGraphAndRemovalResettle) {
  World w(make_scene(1, LayoutKind::kExplicit), {make_box_model()});
  const int lower = w.add_object(0, pose_from_xyz_rpy({0, 0, 0.0155}, {0, 0, 0}));
  const int upper = w.add_object(0, pose_from_xyz_rpy({0.005, 0, 0.0465}, {0, 0, 0.4}));
  const int apart = w.add_object(0, pose_from_xyz_rpy({0.12, 0.05, 0.0155}, {0, 0, 0}));
  ASSERT_TRUE(w.settle().settled);
  const auto graph = w.support_graph();
  ASSERT_EQ(graph.size(), 1u);
  EXPECT_EQ(graph[0], std::make_pair(upper, lower));
  w.remove(lower);
  EXPECT_THROW(w.remove(17), InputError);
  ASSERT_TRUE(w.settle().settled);
  const auto gt = w.ground_truth();
  EXPECT_NEAR(gt[static_cast<std::size_t>(upper)].X_WO.translation().z(), 0.015, 0.0015);
  EXPECT_TRUE(w.support_graph().empty());
  EXPECT_EQ(w.in_bin(), (std::vector<int>{upper, apart}));
}

}  // namespace
}  // namespace binpick::sim
