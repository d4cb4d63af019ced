#include "binpick/core/error.hpp"
#include "binpick/core/mesh.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace binpick {
namespace {

const std::filesystem::path kAssets = BINPICK_SHARED_ASSETS;

TEST(MeshTest, BoxMeasurements) {
  const TriangleMesh box = make_box_mesh({0.1, 0.2, 0.3});
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_NEAR(box.area(), 8 * (0.02 + 0.03 + 0.06), 1e-12);
  EXPECT_NEAR(box.volume(), 8 * 0.006, 1e-12);  // positive: outward orientation
  EXPECT_TRUE(box.is_watertight());
  EXPECT_NEAR(box.diameter(), 2 * std::sqrt(0.01 + 0.04 + 0.09), 1e-12);
  EXPECT_TRUE(box.centroid().norm() < 1e-12);
  EXPECT_NEAR(box.bounding_box().size().z(), 0.6, 1e-12);
}

TEST(MeshTest, OpenMeshIsNotWatertight) {
  TriangleMesh box = make_box_mesh({1, 1, 1});
  box.triangles.pop_back();
  EXPECT_FALSE(box.is_watertight());
}

TEST(MeshTest, StlRoundTripAndWeld) {
  const TriangleMesh box = make_box_mesh({0.01, 0.02, 0.03}).transformed(pose_from_xyz_rpy({0.1, 0, 0}, {0.1, 0.2, 0.3}));
  const auto dir = std::filesystem::temp_directory_path() / "binpick_test_mesh";
  std::filesystem::create_directories(dir);
  save_stl(box, dir / "box.stl");
  save_obj(box, dir / "box.obj");
  for (const char* name : {"box.stl", "box.obj"}) {
    const TriangleMesh back = load_mesh(dir / name);
    EXPECT_EQ(back.triangles.size(), 12u) << name;
    EXPECT_EQ(back.vertices.size(), 8u) << name;  // STL triangles welded back to shared vertices
    EXPECT_TRUE(back.is_watertight()) << name;
    EXPECT_NEAR(back.volume(), box.volume(), 1e-9) << name;
  }
  const TriangleMesh mm = load_mesh(dir / "box.stl", 1000.0);
  EXPECT_NEAR(mm.volume(), box.volume() * 1e9, 1e-2);
}

TEST(MeshTest, BadFilesGiveClearErrors) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_test_mesh_bad";
  std::filesystem::create_directories(dir);
  EXPECT_THROW((void)load_mesh(dir / "missing.stl"), InputError);
  std::ofstream(dir / "part.xyzq") << "hello";
  try {
    (void)load_mesh(dir / "part.xyzq");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "part.xyzq").string() +
                  ": unknown mesh format '.xyzq' (expected STL, OBJ, PLY, DAE or another format assimp reads)");
  }
  std::ofstream(dir / "garbage.stl") << "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0\nendsolid\n";
  EXPECT_THROW((void)load_mesh(dir / "garbage.stl"), InputError);
  EXPECT_THROW((void)load_mesh(dir / "garbage.stl", -1.0), InputError);
}

TEST(MeshTest, LoadsRealThirdPartyMeshes) {
  if (!std::filesystem::exists(kAssets)) GTEST_SKIP() << "../shared/assets not present";
  // T-LESS obj_05 is an STL in millimetres.
  const TriangleMesh tless = load_mesh(kAssets / "tless_subset/obj_05.stl", 0.001);
  EXPECT_GT(tless.triangles.size(), 20000u);
  EXPECT_NEAR(tless.bounding_box().size().x(), 0.0855, 0.001);
  const TriangleMesh arm = load_mesh(kAssets / "motoman_mh5_support/meshes/mh5/collision/MH5_S_AXIS.stl");
  EXPECT_NEAR(arm.bounding_box().size().x(), 0.245, 0.002);
}

}  // namespace
}  // namespace binpick
