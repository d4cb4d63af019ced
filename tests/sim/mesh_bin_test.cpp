#include "binpick/sim/world.hpp"

#include "binpick/core/error.hpp"
#include "sim_fixtures.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace binpick::sim {
namespace {

// The ARIAC 2024 parts bin as a static triangle-mesh bin (scene key bin.mesh): its inner floor is
// at z = 0.203 m in the file, inside 0.60 x 0.60 m walls; the pose puts that floor at z = 0.
TEST(MeshBin, HoldsADroppedHeap) {
  const std::filesystem::path file =
      std::filesystem::path(BINPICK_SHARED_ASSETS) / "ariac2024_models" / "parts_bin" / "meshes" / "bin_exterior.stl";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "absent: " << file;
  // Through the scene keys, as a scene file would give it.
  const std::string yaml =
      "bin:\n  inner_size: [0.60, 0.60, 0.52]\n  mesh: " + file.string() +
      "\n  scale: 1\n  pose: {position: [0, 0, -0.203]}\nobjects:\n  - model: model_stub.yaml\n    count: 12\n";
  const Scene scene = parse_scene(yaml, std::filesystem::path(BINPICK_TEST_DATA) / "scenes" / "mesh_bin.yaml");
  ASSERT_EQ(scene.bin.mesh, file.lexically_normal());
  EXPECT_DOUBLE_EQ(scene.bin.mesh_scale, 1.0);
  EXPECT_DOUBLE_EQ(scene.bin.X_WB.translation().z(), -0.203);
  World w(scene, {sim_test::make_casting_model()});
  Rng rng = make_rng(5, 0, "drop");
  const SettleReport r = w.populate(rng);
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.left_bin.empty());
  for (const auto& s : w.ground_truth()) {
    EXPECT_TRUE(s.in_bin);
    // Resting on the mesh floor (a casting's centre is 1.5-3.5 cm above what it lies on), not
    // fallen through it, and inside the walls.
    EXPECT_GT(s.X_WO.translation().z(), 0.005) << "object " << s.id;
    EXPECT_LT(s.X_WO.translation().z(), 0.12) << "object " << s.id;
    EXPECT_LT(std::abs(s.X_WO.translation().x()), 0.30);
    EXPECT_LT(std::abs(s.X_WO.translation().y()), 0.30);
  }
  const ContactStats stats = w.contact_stats();
  EXPECT_GT(stats.bin_pairs, 0);
  EXPECT_LT(stats.max_bin_penetration, 0.002);
}

// The mesh, not the box bin, holds the objects: with the mesh floor raised to z = 3 cm they rest
// on it, higher than anything could lie on the box bin's floor at z = 0.
TEST(MeshBin, ObjectsRestOnTheMeshFloorWherePoseXWBPutsIt) {
  const std::filesystem::path file =
      std::filesystem::path(BINPICK_SHARED_ASSETS) / "ariac2024_models" / "parts_bin" / "meshes" / "bin_exterior.stl";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "absent: " << file;
  Scene scene = sim_test::make_scene(3);
  scene.bin.mesh = file;
  scene.bin.inner_size = {0.60, 0.60, 0.52};
  scene.bin.X_WB.translation() = Eigen::Vector3d(0, 0, -0.173);
  World w(scene, {sim_test::make_box_model()});
  Rng rng = make_rng(6, 0, "drop");
  ASSERT_TRUE(w.populate(rng).settled);
  for (const auto& s : w.ground_truth()) {
    EXPECT_TRUE(s.in_bin);
    EXPECT_GT(s.X_WO.translation().z(), 0.03 + 0.009) << "object " << s.id;  // box half heights >= 1.5 cm
  }
}

TEST(MeshBin, MissingMeshFileIsAnInputError) {
  Scene scene = sim_test::make_scene(1);
  scene.bin.mesh = "/nonexistent/bin.stl";
  EXPECT_THROW(World w(scene, {sim_test::make_box_model()}), InputError);
}

}  // namespace
}  // namespace binpick::sim
