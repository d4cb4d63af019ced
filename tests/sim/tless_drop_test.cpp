#include "binpick/sim/world.hpp"

#include "binpick/core/mesh.hpp"
#include "sim_fixtures.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace binpick::sim {
namespace {

// A T-LESS part (arbitrary mesh, no convex parts): decomposed with HACD and dropped.
TEST(TlessDrop, DecomposedMeshDropsAndSettlesInTheBin) {
  const std::filesystem::path file = std::filesystem::path(BINPICK_SHARED_ASSETS) / "tless_subset" / "obj_05.stl";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "absent: " << file;
  ObjectModel model;
  model.name = "tless_obj_05";
  model.source = file;
  model.mesh = load_mesh(file, 0.001);  // T-LESS meshes are in millimetres
  model.mass = 0.05;
  Scene scene = sim_test::make_scene(4);
  World w(scene, {model});
  Rng rng = make_rng(9, 0, "drop");
  const SettleReport r = w.populate(rng);
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.left_bin.empty());
  for (const auto& s : w.ground_truth()) {
    EXPECT_TRUE(s.in_bin);
    EXPECT_GT(s.X_WO.translation().z(), -0.005);
    EXPECT_LT(s.X_WO.translation().z(), 0.1);
  }
}

}  // namespace
}  // namespace binpick::sim
