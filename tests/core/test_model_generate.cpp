// The project's own models: geometry as specified and byte-identical regeneration.
#include "binpick/core/file_util.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

namespace binpick {
namespace {

namespace fs = std::filesystem;
const fs::path kCommittedModels = fs::path(BINPICK_SOURCE_DIR) / "models";

// Every vertex lies behind (or on) every face plane: the mesh is convex.
bool is_convex(const TriangleMesh& m) {
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const Eigen::Vector3d n = m.face_normal(t), p = m.vertices[m.triangles[t][0]];
    for (const auto& v : m.vertices)
      if (n.dot(v - p) > 1e-9) return false;
  }
  return true;
}

TEST(ModelGenerate, RegeneratingGivesByteIdenticalFiles) {
  const fs::path out = fs::temp_directory_path() / ("binpick_test_model_generate_" + std::to_string(::getpid()));
  fs::remove_all(out);
  generate_project_models(out);
  int compared = 0;
  for (const char* name : {"block", "casting"})
    for (const auto& e : fs::directory_iterator(out / name)) {
      const fs::path committed = kCommittedModels / name / e.path().filename();
      ASSERT_TRUE(fs::exists(committed)) << committed << " is not committed";
      EXPECT_EQ(read_text_file(e.path()), read_text_file(committed))
          << committed << " differs from the generator's output: run binpick_generate_models";
      ++compared;
    }
  EXPECT_EQ(compared, 2 + 1 + 4 + 1) << "block: stl, part, yaml; casting: stl, 3 parts, yaml";
}

TEST(ModelGenerate, BlockIsAPolyhedronWithTenFacesBesidesItsBase) {
  const GeneratedModel g = make_block_model();
  EXPECT_TRUE(g.mesh.is_watertight());
  EXPECT_GT(g.mesh.volume(), 0);
  EXPECT_TRUE(is_convex(g.mesh));
  const Eigen::Vector3d size = g.mesh.bounding_box().size();
  EXPECT_NEAR(size.x(), 0.060, 1e-12);
  EXPECT_NEAR(size.y(), 0.045, 1e-12);
  EXPECT_NEAR(size.z(), 0.035, 1e-12);
  const MeshFeatures f = extract_features(g.mesh);
  ASSERT_EQ(f.planes.size(), 11u);
  double area = 0;
  int seen_from_above = 0, oblique = 0;
  for (const auto& p : f.planes) {
    area += p.area;
    EXPECT_GT(p.area, 1e-4) << "every face is big enough to be seen";
    if (p.normal_O.z() > 0.3) ++seen_from_above;
    if (p.normal_O.cwiseAbs().maxCoeff() < 1 - 1e-9) ++oblique;
  }
  EXPECT_NEAR(area, g.mesh.area(), 1e-12);
  // Lying on its base, five faces look up: 20 blocks show ~100 planes, as in the paper (97).
  EXPECT_EQ(seen_from_above, 5);
  EXPECT_EQ(oblique, 5);
  EXPECT_EQ(extract_model(g.mesh, "block").symmetries.size(), 1u) << "orientation fully constrained";
  ASSERT_EQ(g.convex_parts.size(), 1u);
}

TEST(ModelGenerate, CastingHasALargeCylinderAndThirteenPlanes) {
  const GeneratedModel g = make_casting_model();
  EXPECT_TRUE(g.mesh.is_watertight());
  EXPECT_GT(g.mesh.volume(), 0);
  EXPECT_LE(g.mesh.triangles.size(), 3000u);
  const Eigen::Vector3d size = g.mesh.bounding_box().size();
  EXPECT_GE(size.maxCoeff(), 0.100);
  EXPECT_LE(size.maxCoeff(), 0.150);
  const MeshFeatures f = extract_features(g.mesh);
  EXPECT_EQ(f.planes.size(), 13u);
  ASSERT_EQ(f.cylinders.size(), 1u);
  EXPECT_NEAR(f.cylinders[0].half_length, 0.035, 1e-12);
  EXPECT_NEAR(f.cylinders[0].radius, 0.020, 2e-4);
  int oblique = 0;
  double area = 0;
  for (const auto& p : f.planes) {
    area += p.area;
    if (p.normal_O.cwiseAbs().maxCoeff() < 1 - 1e-9) ++oblique;
  }
  EXPECT_GE(oblique, 5) << "faces that are not axis-aligned constrain the orientation";
  EXPECT_NEAR(area + f.cylinders[0].area, g.mesh.area(), 1e-9);
  EXPECT_EQ(extract_model(g.mesh, "casting").symmetries.size(), 1u);
  ASSERT_EQ(g.convex_parts.size(), 3u);
  double parts_volume = 0;
  for (const auto& part : g.convex_parts) {
    EXPECT_TRUE(part.is_watertight());
    EXPECT_TRUE(is_convex(part));
    parts_volume += part.volume();
  }
  // The parts overlap (the web reaches into the cylinder), so together they exceed the solid.
  EXPECT_GT(parts_volume, g.mesh.volume());
  // Every mesh vertex lies in (or on) some convex part: the parts cover the solid.
  for (const auto& v : g.mesh.vertices) {
    bool covered = false;
    for (const auto& part : g.convex_parts) {
      bool inside = true;
      for (std::size_t t = 0; t < part.triangles.size() && inside; ++t)
        inside = part.face_normal(t).dot(v - part.vertices[part.triangles[t][0]]) <= 1e-9;
      covered |= inside;
    }
    EXPECT_TRUE(covered) << v.transpose();
  }
}

}  // namespace
}  // namespace binpick
