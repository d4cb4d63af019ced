#include "binpick/sim/world.hpp"

#include "binpick/core/error.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::sim {
namespace {

struct TopView {
  Eigen::Vector2d lo, hi;
};

/// Top-view bounding rectangle of an object's boundary box at X_WO.
TopView top_view(const ObjectModel& model, const Pose& X_WO) {
  TopView v{Eigen::Vector2d::Constant(1e9), Eigen::Vector2d::Constant(-1e9)};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1 ? 1 : -1) * model.boundary_box.half_extents.x(),
                                 (c & 2 ? 1 : -1) * model.boundary_box.half_extents.y(),
                                 (c & 4 ? 1 : -1) * model.boundary_box.half_extents.z());
    const Eigen::Vector3d p = X_WO * (model.boundary_box.X_AB * corner);
    v.lo = v.lo.cwiseMin(p.head<2>());
    v.hi = v.hi.cwiseMax(p.head<2>());
  }
  return v;
}

/// Lowest point of the object's convex parts in the world.
double lowest_z(const ObjectModel& model, const Pose& X_WO) {
  double z = 1e9;
  for (const auto& part : model.convex_parts) {
    for (const auto& p : part.vertices) z = std::min(z, (X_WO * p).z());
  }
  return z;
}

TEST(Layout, PaperSimLaysTwentyObjectsApartOnTheFloor) {
  for (const ObjectModel& model : {sim_test::make_box_model(), sim_test::make_casting_model()}) {
    World w(sim_test::make_scene(20, LayoutKind::kPaperSim), {model});
    Rng rng = make_rng(1, 0, "layout");
    const SettleReport r = w.populate(rng);
    EXPECT_TRUE(r.settled) << model.name;
    EXPECT_TRUE(r.left_bin.empty());
    const auto gt = w.ground_truth();
    ASSERT_EQ(gt.size(), 20u);
    std::vector<TopView> views;
    for (const auto& s : gt) {
      ASSERT_TRUE(s.in_bin);
      // On the floor: the lowest point touches it (within the margin), nothing rests on another.
      EXPECT_NEAR(lowest_z(model, s.X_WO), 0.0, 0.0025) << model.name << " object " << s.id;
      views.push_back(top_view(model, s.X_WO));
    }
    EXPECT_TRUE(w.support_graph().empty());
    for (std::size_t i = 0; i < views.size(); ++i) {
      for (std::size_t j = i + 1; j < views.size(); ++j) {
        const bool overlap = views[i].lo.x() < views[j].hi.x() && views[j].lo.x() < views[i].hi.x() &&
                             views[i].lo.y() < views[j].hi.y() && views[j].lo.y() < views[i].hi.y();
        EXPECT_FALSE(overlap) << model.name << ": objects " << i << " and " << j << " overlap in top view";
      }
    }
  }
}

TEST(Layout, PaperSimTooManyObjectsIsAClearError) {
  World w(sim_test::make_scene(200, LayoutKind::kPaperSim), {sim_test::make_casting_model()});
  Rng rng(1);
  try {
    w.populate(rng);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("layout paper-sim placed only"), std::string::npos) << e.what();
  }
}

TEST(Layout, ExperimentThreeCastingsTwoOnTopOfOne) {
  // The paper's §8 experiment: one casting below, two resting partly on it (explicit poses).
  Scene scene = sim_test::make_scene(3, LayoutKind::kExplicit);
  scene.drop.placed = {
      PlacedObject{0, pose_from_xyz_rpy({0.0, 0.0, 0.0125}, {0, 0, 0})},
      PlacedObject{0, pose_from_xyz_rpy({-0.02, -0.03, 0.06}, {0, 0, 1.57})},
      PlacedObject{0, pose_from_xyz_rpy({0.02, 0.03, 0.06}, {0, 0, 1.57})},
  };
  World w(scene, {sim_test::make_casting_model()});
  Rng unused(0);
  const SettleReport r = w.populate(unused);
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.left_bin.empty());
  const auto gt = w.ground_truth();
  ASSERT_EQ(gt.size(), 3u);
  EXPECT_LT(gt[0].X_WO.translation().z(), gt[1].X_WO.translation().z() - 0.01);
  EXPECT_LT(gt[0].X_WO.translation().z(), gt[2].X_WO.translation().z() - 0.01);
  EXPECT_NEAR(gt[0].X_WO.translation().z(), 0.012, 0.002);  // flat on the floor
  const auto graph = w.support_graph();
  EXPECT_NE(std::find(graph.begin(), graph.end(), std::make_pair(1, 0)), graph.end());
  EXPECT_NE(std::find(graph.begin(), graph.end(), std::make_pair(2, 0)), graph.end());
}

}  // namespace
}  // namespace binpick::sim
