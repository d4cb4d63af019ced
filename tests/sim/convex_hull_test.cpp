#include "binpick/sim/convex_hull.hpp"
#include "binpick/sim/decomposition.hpp"
#include "binpick/sim/stable_poses.hpp"

#include "binpick/core/error.hpp"
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::sim {
namespace {

TEST(ConvexHull, BoxHullHasBoxVolumeAndInertia) {
  const Eigen::Vector3d h(0.03, 0.02, 0.01);
  const TriangleMesh hull = convex_hull(make_box_mesh(h).vertices);
  ASSERT_FALSE(hull.empty());
  EXPECT_EQ(hull.triangles.size(), 12u);
  EXPECT_TRUE(hull.is_watertight());
  const MassProperties mp = mass_properties(hull);
  EXPECT_NEAR(mp.volume, 8 * h.prod(), 1e-12);
  EXPECT_NEAR(mp.center_of_mass.norm(), 0.0, 1e-12);
  // Solid box: I_xx = V (b² + c²) / 3 with half extents a, b, c.
  EXPECT_NEAR(mp.inertia_per_density(0, 0), mp.volume * (h.y() * h.y() + h.z() * h.z()) / 3, 1e-15);
  EXPECT_NEAR(mp.inertia_per_density(2, 2), mp.volume * (h.x() * h.x() + h.y() * h.y()) / 3, 1e-15);
  EXPECT_NEAR(mp.inertia_per_density(0, 1), 0.0, 1e-15);
}

TEST(ConvexHull, ShrinkMovesFacesInwards) {
  const TriangleMesh hull = convex_hull(make_box_mesh({0.03, 0.02, 0.01}).vertices, 0.001);
  ASSERT_FALSE(hull.empty());
  EXPECT_NEAR(hull.bounding_box().size().z(), 0.018, 1e-5);  // Bullet shrinks in float
}

TEST(ConvexHull, DegenerateInputGivesEmptyHull) {
  EXPECT_TRUE(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).empty());
  EXPECT_TRUE(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}).empty());
}

TEST(PhysicsParts, NoPartsAndDecompositionOffNamesTheModel) {
  ObjectModel m = sim_test::make_box_model();
  m.name = "bracket";
  m.source = "models/bracket/bracket.yaml";
  m.convex_parts.clear();
  try {
    (void)physics_parts(m, false);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "model 'bracket' (models/bracket/bracket.yaml): no convex_parts and drop.decompose is off: expected convex "
                 "parts in the model or decomposition enabled");
  }
}

TEST(PhysicsParts, FlatConvexPartIsRejected) {
  ObjectModel m = sim_test::make_box_model();
  m.convex_parts[0].vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW((void)physics_parts(m, true), InputError);
}

TEST(Decomposition, ConcaveUShapeSplitsIntoSeveralParts) {
  // A U of three boxes welded into one closed surface is not convex: its hull is much larger.
  // A U of 2 cm voxels: a closed, non-convex surface whose hull is much larger.
  const TriangleMesh u = sim_test::make_voxel_mesh(
      {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {0, 0, 1}, {0, 0, 2}, {0, 0, 3}, {4, 0, 1}, {4, 0, 2}, {4, 0, 3}},
      0.02);
  ASSERT_TRUE(u.is_watertight());
  const std::vector<TriangleMesh> parts = decompose_convex(u, "u-shape");
  ASSERT_FALSE(parts.empty());
  double total = 0.0;
  for (const auto& p : parts) total += mass_properties(p).volume;
  const double hull_volume = mass_properties(convex_hull(u.vertices)).volume;
  if (!have_hacd()) GTEST_SKIP() << "built without HACD: single hull fallback";
  EXPECT_GE(parts.size(), 2u);
  EXPECT_LT(total, 0.8 * hull_volume);
}

TEST(StablePoses, BoxRestsOnEachOfItsSixFaces) {
  const std::vector<Eigen::Vector3d> points = make_box_mesh({0.03, 0.02, 0.01}).vertices;
  const auto poses = stable_resting_poses(points, Eigen::Vector3d::Zero());
  ASSERT_EQ(poses.size(), 6u);
  // The largest face first, resting with the origin at its half height.
  EXPECT_NEAR(poses[0].origin_height, 0.01, 1e-9);
  for (const auto& p : poses) {
    double min_z = 1e9;
    for (const auto& q : points) min_z = std::min(min_z, (p.R_WO * q).z() + p.origin_height);
    EXPECT_NEAR(min_z, 0.0, 1e-9);
  }
}

TEST(StablePoses, TopHeavyOffsetComExcludesFaces) {
  // Centre of mass shifted beyond one side face: resting on that side's neighbours is unstable.
  const std::vector<Eigen::Vector3d> points = make_box_mesh({0.03, 0.02, 0.01}).vertices;
  const auto poses = stable_resting_poses(points, Eigen::Vector3d(0.029, 0, 0));
  EXPECT_LT(poses.size(), 6u);
  EXPECT_GE(poses.size(), 1u);
}

}  // namespace
}  // namespace binpick::sim
