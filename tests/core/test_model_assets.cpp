// Extraction on real meshes nobody here made (T-LESS CAD parts in mm, ARIAC parts), read from
// ../shared/assets when it exists. Prints the figures (planes, cylinders, covered area ratio,
// symmetries) so a run documents them.
#include "binpick/core/error.hpp"
#include "binpick/core/model_extract.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace binpick {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const fs::path kAssets = BINPICK_SHARED_ASSETS;

#define SKIP_WITHOUT_ASSETS(sub) \
  if (!fs::is_directory(kAssets / (sub))) GTEST_SKIP() << (kAssets / (sub)) << " not present"

struct Figures {
  ObjectModel model;
  double covered = 0;  ///< feature area / mesh area
};

Figures extract_and_print(const fs::path& path, double scale, const ModelExtractParams& params = {}) {
  Figures f;
  f.model = extract_model(load_mesh(path, scale), path.filename().string(), params);
  double a = 0;
  for (const auto& p : f.model.planes) a += p.area;
  for (const auto& c : f.model.cylinders) a += c.area;
  f.covered = a / f.model.mesh.area();
  std::printf("  %-28s %6zu tris  %4zu planes  %4zu cylinders  covered %5.1f %%  symmetries %zu%s  box %.1f x %.1f x %.1f mm\n",
              path.filename().string().c_str(), f.model.mesh.triangles.size(), f.model.planes.size(), f.model.cylinders.size(),
              100 * f.covered, f.model.symmetries.size(),
              f.model.continuous_symmetry_axis_O.norm() > 0 ? " + revolution axis" : "",
              2e3 * f.model.boundary_box.half_extents.x(), 2e3 * f.model.boundary_box.half_extents.y(),
              2e3 * f.model.boundary_box.half_extents.z());
  return f;
}

TEST(ModelAssets, TlessPartsGivePlausibleFeatures) {
  SKIP_WITHOUT_ASSETS("tless_subset");
  for (const char* id : {"obj_04", "obj_05", "obj_06", "obj_08", "obj_09", "obj_13", "obj_19"}) {
    SCOPED_TRACE(id);
    const Figures f = extract_and_print(kAssets / "tless_subset" / (std::string(id) + ".stl"), 0.001);
    // CAD parts of 4-18 cm with planar faces and fillets: a handful to a few hundred planes.
    EXPECT_GE(f.model.planes.size(), 5u);
    EXPECT_LE(f.model.planes.size(), 600u);
    EXPECT_GT(f.covered, 0.6) << "most of the surface is planes or cylinders";
    EXPECT_LE(f.covered, 1.0 + 1e-9);
    EXPECT_EQ(f.model.pairs.size(),
              static_cast<std::size_t>(usable_feature_count(f.model) * (usable_feature_count(f.model) - 1)));
    EXPECT_GT(f.model.diameter, 0.05);
    EXPECT_LT(f.model.diameter, 0.2);
    for (const auto& v : f.model.mesh.vertices) ASSERT_TRUE(f.model.boundary_box.contains(v, 1e-9));
  }
}

TEST(ModelAssets, TlessObj04HasARevolutionAxisUpToSmallDetails) {
  SKIP_WITHOUT_ASSETS("tless_subset");
  const fs::path path = kAssets / "tless_subset" / "obj_04.stl";
  // Up to small details (97 % of the surface within 2 % of the diameter, none farther than 10 %),
  // as BOP declares T-LESS's symmetries, the part is a body of revolution…
  const Figures f = extract_and_print(path, 0.001);
  EXPECT_NEAR(std::abs(f.model.continuous_symmetry_axis_O.z()), 1.0, 1e-3);
  // …strictly (0.5 % of the diameter, 98 % of the surface) its key breaks the symmetry.
  ModelExtractParams strict;
  strict.symmetry_tol = 0.005;
  strict.symmetry_inlier_fraction = 0.98;
  EXPECT_EQ(extract_and_print(path, 0.001, strict).model.continuous_symmetry_axis_O, Eigen::Vector3d::Zero());
  // No detail may move farther than symmetry_max_deviation: at 5 % of the diameter it has none.
  ModelExtractParams no_far_details;
  no_far_details.symmetry_max_deviation = 0.05;
  EXPECT_EQ(extract_and_print(path, 0.001, no_far_details).model.continuous_symmetry_axis_O, Eigen::Vector3d::Zero());
  // A large cylinder along z is found.
  ASSERT_FALSE(f.model.cylinders.empty());
  EXPECT_NEAR(std::abs(f.model.cylinders[0].axis_O.z()), 1.0, 1e-3);
  EXPECT_NEAR(f.model.cylinders[0].radius, 0.020, 5e-4);
}

TEST(ModelAssets, TlessPartsSymmetricUpToSmallDetails) {
  SKIP_WITHOUT_ASSETS("tless_subset");
  // Half turns that keep 97 % of the surface within 2 % of the diameter: obj_05, 06, 08 (about
  // their long sides' normal) and obj_19; obj_09 and obj_13 turned keep less (96 %, 95 %).
  for (const auto& [name, count] : std::vector<std::pair<std::string, std::size_t>>{
           {"obj_05", 2}, {"obj_06", 2}, {"obj_08", 2}, {"obj_09", 1}, {"obj_13", 1}, {"obj_19", 2}}) {
    SCOPED_TRACE(name);
    const Figures f = extract_and_print(kAssets / "tless_subset" / (name + ".stl"), 0.001);
    EXPECT_EQ(f.model.symmetries.size(), count);
    EXPECT_EQ(f.model.continuous_symmetry_axis_O, Eigen::Vector3d::Zero());
    for (const auto& R : f.model.symmetries)
      if (count == 2 && rotation_angle_between(R, Eigen::Matrix3d::Identity()) > 1e-3)
        EXPECT_NEAR(rotation_angle_between(R, Eigen::Matrix3d::Identity()), 3.14159265358979, 1e-2) << "a half turn";
  }
}

TEST(ModelAssets, TlessInMillimetresWithoutScaleIsAUnitsError) {
  SKIP_WITHOUT_ASSETS("tless_subset");
  const fs::path path = kAssets / "tless_subset" / "obj_08.stl";
  try {
    extract_model(load_mesh(path, 1.0), path.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() +
                                         ": the part is 177.8 m across, more than 2 m: wrong units? A mesh in "
                                         "millimetres needs scale: 0.001");
  }
}

TEST(ModelAssets, Ariac2024PartsAndTheirSymmetries) {
  SKIP_WITHOUT_ASSETS("ariac2024_models");
  const fs::path a = kAssets / "ariac2024_models";
  for (const char* p : {"battery/meshes/battery_collision.stl", "pump/meshes/pump_base.stl",
                        "regulator/meshes/regulator_collision.stl", "sensor/meshes/sensor_collision.stl"}) {
    SCOPED_TRACE(p);
    const Figures f = extract_and_print(a / p, 1.0);
    EXPECT_GE(f.model.planes.size(), 5u);
    EXPECT_GT(f.covered, 0.6);
  }
  // A cube (the pump's collision box) has 24 rotations; the battery box three unequal sides: 4.
  EXPECT_EQ(extract_and_print(a / "pump/meshes/pump_collision.stl", 1.0).model.symmetries.size(), 24u);
  EXPECT_EQ(extract_and_print(a / "battery/meshes/battery_base.stl", 1.0).model.symmetries.size(), 4u);
  // Pegs and the pump body are bodies of revolution.
  for (const char* p : {"sensor/meshes/sensor_peg.stl", "regulator/meshes/regulator_long_peg.stl", "pump/meshes/pump_base.stl"}) {
    SCOPED_TRACE(p);
    const Figures f = extract_and_print(a / p, 1.0);
    EXPECT_GT(f.model.continuous_symmetry_axis_O.norm(), 0.5);
    ASSERT_FALSE(f.model.cylinders.empty());
    EXPECT_GT(std::abs(f.model.cylinders[0].axis_O.dot(f.model.continuous_symmetry_axis_O)), 0.999);
  }
}

TEST(ModelAssets, Ariac2020PartsImportOrFailClearly) {
  SKIP_WITHOUT_ASSETS("ariac_parts");
  // assimp 5.2 rejects these COLLADA files (an <image> without data, "Invalid texture"); the error
  // must name the file. Should the loader learn to skip the empty image, they must extract.
  for (const char* p : {"disk_part_red_ariac/meshes/disk.dae", "gear_part_red_ariac/meshes/gear.dae",
                        "gasket_part_red_ariac/meshes/gasket_red.dae", "piston_rod_part_red_ariac/meshes/piston_rod.dae",
                        "pulley_part_red_ariac/meshes/pulley.dae"}) {
    SCOPED_TRACE(p);
    const fs::path path = kAssets / "ariac_parts" / p;
    TriangleMesh mesh;
    try {
      mesh = load_mesh(path, 1.0);
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), path.string() +
                                           ": assimp could not import the mesh: Collada: Invalid texture, "
                                           "no data or file reference given");
      continue;
    }
    const ObjectModel m = extract_model(mesh, p);
    EXPECT_GE(m.planes.size(), 2u);
    if (std::string(p).find("disk") != std::string::npos) {
      EXPECT_GT(m.continuous_symmetry_axis_O.norm() + (m.symmetries.size() > 2 ? 1.0 : 0.0), 0.5) << "the disk is round";
    }
  }
  // The bin in the same folder imports (mm units from the file) and is a large open box.
  const Figures bin = extract_and_print(kAssets / "ariac_parts" / "workcell_bin" / "meshes" / "bin.dae", 1.0);
  EXPECT_GE(bin.model.planes.size(), 5u);
  EXPECT_FALSE(bin.model.mesh.is_watertight());
  std::string why;
  EXPECT_FALSE(usable_as_dynamic_body(bin.model, &why));
  EXPECT_THAT(why, HasSubstr("not watertight"));
}

}  // namespace
}  // namespace binpick
