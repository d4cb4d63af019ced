// Feature extraction, pair table, boundary box, symmetries and mesh validation on exact meshes.
#include "binpick/core/error.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace binpick {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

template <class F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError thrown)";
}

// Every vertex of every face lies inside the face's covering rectangle, on its plane.
void expect_rectangles_cover_faces(const TriangleMesh& mesh, const MeshFeatures& f) {
  ASSERT_EQ(f.planes.size(), f.plane_triangles.size());
  for (std::size_t i = 0; i < f.planes.size(); ++i) {
    const PlanarFeature& p = f.planes[i];
    EXPECT_NEAR(p.normal_O.norm(), 1.0, 1e-12);
    EXPECT_NEAR(p.rect_axis_u_O.dot(p.normal_O), 0.0, 1e-9);
    EXPECT_NEAR(p.rect_axis_u_O.cross(p.rect_axis_v_O).dot(p.normal_O), 1.0, 1e-9) << "n = u x v";
    double face_area = 0;
    for (int t : f.plane_triangles[i]) {
      face_area += mesh.face_area(t);
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d d = mesh.vertices[mesh.triangles[t][k]] - p.rect_center_O;
        EXPECT_LE(std::abs(d.dot(p.rect_axis_u_O)), p.rect_half_u + 1e-9) << "plane " << i;
        EXPECT_LE(std::abs(d.dot(p.rect_axis_v_O)), p.rect_half_v + 1e-9) << "plane " << i;
        EXPECT_NEAR(d.dot(p.normal_O), 0.0, 1e-6) << "plane " << i;
      }
    }
    EXPECT_NEAR(face_area, p.area, 1e-12);
    EXPECT_GE(4 * p.rect_half_u * p.rect_half_v, p.area - 1e-12) << "the rectangle covers the face";
  }
}

TEST(ModelExtract, CubeHasSixSquareFacesAnd24Symmetries) {
  const ObjectModel m = extract_model(make_box_mesh({0.02, 0.02, 0.02}), "cube");
  ASSERT_EQ(m.planes.size(), 6u);
  EXPECT_TRUE(m.cylinders.empty());
  for (const auto& p : m.planes) {
    EXPECT_NEAR(p.area, 0.04 * 0.04, 1e-12);
    EXPECT_NEAR(p.offset, 0.02, 1e-12);
    EXPECT_NEAR(p.rect_half_u, 0.02, 1e-12);
    EXPECT_NEAR(p.rect_half_v, 0.02, 1e-12);
  }
  EXPECT_EQ(m.pairs.size(), 30u);
  EXPECT_EQ(m.symmetries.size(), 24u);
  EXPECT_EQ(m.continuous_symmetry_axis_O, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < m.symmetries.size(); ++i) {
    EXPECT_NEAR(m.symmetries[i].determinant(), 1.0, 1e-9);
    for (std::size_t j = 0; j < i; ++j) EXPECT_GT(rotation_angle_between(m.symmetries[i], m.symmetries[j]), 0.1);
  }
  EXPECT_NEAR(m.boundary_box.volume(), std::pow(0.04, 3), 1e-12);
  EXPECT_NEAR(m.diameter, 0.04 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(m.mass, 1000.0 * std::pow(0.04, 3), 1e-9);
}

TEST(ModelExtract, BoxSymmetryGroupsFollowTheirSides) {
  // Three different sides: the Klein four-group; a square prism: the dihedral group of order 8.
  EXPECT_EQ(extract_model(make_box_mesh({0.03, 0.02, 0.01}), "box").symmetries.size(), 4u);
  EXPECT_EQ(extract_model(make_box_mesh({0.02, 0.02, 0.05}), "prism").symmetries.size(), 8u);
}

TEST(ModelExtract, SymmetriesMapTheMeshOntoItself) {
  const ObjectModel m = extract_model(make_box_mesh({0.03, 0.02, 0.01}), "box");
  for (const auto& R : m.symmetries)
    for (const auto& v : m.mesh.vertices) {
      const Eigen::Vector3d w = R * (v - m.symmetry_center_O) + m.symmetry_center_O;
      double best = 1e9;
      for (const auto& u : m.mesh.vertices) best = std::min(best, (u - w).norm());
      EXPECT_LT(best, 1e-9);
    }
}

TEST(ModelExtract, PolygonalCylinderGivesItsAxisRadiusAndRevolutionSymmetry) {
  // The casting's first convex part is a 32-gon prism, Ø40 × 70 mm, axis x.
  const TriangleMesh prism = make_casting_model().convex_parts.at(0);
  const ObjectModel m = extract_model(prism, "prism32");
  ASSERT_EQ(m.cylinders.size(), 1u);
  const CylindricalFeature& c = m.cylinders[0];
  EXPECT_NEAR(std::abs(c.axis_O.x()), 1.0, 1e-9);
  EXPECT_NEAR(c.radius, 0.020, 0.0002);  // between the inscribed and circumscribed circles
  EXPECT_NEAR(c.half_length, 0.035, 1e-9);
  EXPECT_TRUE(c.convex);
  EXPECT_NEAR(c.center_O.norm(), 0.0, 1e-6);
  EXPECT_EQ(m.planes.size(), 2u) << "the two end faces";
  EXPECT_EQ(usable_feature_count(m), 3);
  EXPECT_EQ(m.pairs.size(), 6u);
  EXPECT_NEAR(std::abs(m.continuous_symmetry_axis_O.x()), 1.0, 1e-6);
  // Revolution axis plus the end-over-end flip.
  ASSERT_EQ(m.symmetries.size(), 2u);
  const Eigen::Matrix3d& F = m.symmetries[1];
  EXPECT_NEAR((F * Eigen::Vector3d::UnitX()).x(), -1.0, 1e-6);
}

TEST(ModelExtract, BoreIsAConcaveCylinder) {
  // The prism turned inside out (normals inwards) is what a bore looks like.
  TriangleMesh bore = make_casting_model().convex_parts.at(0);
  for (auto& t : bore.triangles) std::swap(t[1], t[2]);
  const MeshFeatures f = extract_features(bore);
  ASSERT_EQ(f.cylinders.size(), 1u);
  EXPECT_FALSE(f.cylinders[0].convex);
}

TEST(ModelExtract, RectanglesCoverEveryFaceVertex) {
  for (const GeneratedModel& g : {make_block_model(), make_casting_model()}) {
    SCOPED_TRACE(g.name);
    const MeshFeatures f = extract_features(g.mesh);
    expect_rectangles_cover_faces(g.mesh, f);
  }
  const TriangleMesh box = make_box_mesh({0.03, 0.02, 0.01});
  expect_rectangles_cover_faces(box, extract_features(box));
}

TEST(ModelExtract, PairTableHoldsEveryOrderedPairOfUsableFeatures) {
  ObjectModel m = extract_model(make_block_model().mesh, "block");
  const int k = usable_feature_count(m);
  EXPECT_EQ(k, 11);
  EXPECT_EQ(m.pairs.size(), static_cast<std::size_t>(k * (k - 1)));
  m.planes[0].ignore = true;
  rebuild_pair_table(m);
  EXPECT_EQ(m.pairs.size(), 10u * 9u);
  for (const auto& pr : m.pairs) {
    EXPECT_FALSE(pr.first == pr.second);
    EXPECT_NE(pr.first.index, 0) << "ignored plane in the table";
    const double expected =
        std::acos(std::clamp(m.planes[pr.first.index].normal_O.dot(m.planes[pr.second.index].normal_O), -1.0, 1.0));
    EXPECT_NEAR(pr.angle, expected, 1e-12);
  }
}

TEST(ModelExtract, BoundaryBoxIsTightAndContainsTheMesh) {
  // The box rotated by an arbitrary rotation: its tight box is itself, not the world AABB.
  const Pose X = pose_from_xyz_rpy({0.01, -0.02, 0.03}, {0.3, -0.5, 1.1});
  const TriangleMesh mesh = make_box_mesh({0.03, 0.02, 0.01}).transformed(X);
  const ObjectModel m = extract_model(mesh, "rotated box");
  EXPECT_NEAR(m.boundary_box.volume(), 0.06 * 0.04 * 0.02, 1e-10);
  for (const auto& v : mesh.vertices) EXPECT_TRUE(m.boundary_box.contains(v, 1e-9));
  EXPECT_EQ(m.symmetries.size(), 4u);
  for (const GeneratedModel& g : {make_block_model(), make_casting_model()}) {
    const ObjectModel gm = extract_model(g.mesh, g.name);
    for (const auto& v : gm.mesh.vertices) EXPECT_TRUE(gm.boundary_box.contains(v, 1e-9)) << g.name;
    EXPECT_LT(gm.boundary_box.volume(), 1.0001 * gm.mesh.bounding_box().size().prod()) << g.name;
  }
}

TEST(ModelExtract, IsDeterministic) {
  const TriangleMesh mesh = make_casting_model().mesh;
  const ObjectModel a = extract_model(mesh, "a"), b = extract_model(mesh, "b");
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    EXPECT_EQ(a.planes[i].normal_O, b.planes[i].normal_O);
    EXPECT_EQ(a.planes[i].rect_center_O, b.planes[i].rect_center_O);
  }
  EXPECT_EQ(a.boundary_box.X_AB.matrix(), b.boundary_box.X_AB.matrix());
}

// ---- bad input ----

TEST(ModelExtractBadInput, EmptyMesh) {
  EXPECT_EQ(input_error_message([] { extract_model(TriangleMesh{}, "empty.stl"); }), "empty.stl: mesh has no triangles");
}

TEST(ModelExtractBadInput, NanVertex) {
  TriangleMesh m = make_box_mesh({0.02, 0.02, 0.02});
  m.vertices[3].y() = std::nan("");
  EXPECT_EQ(input_error_message([&] { extract_model(m, "nan.stl"); }), "nan.stl: vertex 3 is not finite (0.02, nan, -0.02)");
}

TEST(ModelExtractBadInput, IndexOutOfRange) {
  TriangleMesh m = make_box_mesh({0.02, 0.02, 0.02});
  m.triangles[5][2] = 8;
  EXPECT_EQ(input_error_message([&] { extract_model(m, "bad.stl"); }),
            "bad.stl: triangle 5 refers to vertex 8 but the mesh has 8 vertices");
}

TEST(ModelExtractBadInput, DegenerateTrianglesAreDroppedWithAWarning) {
  TriangleMesh m = make_box_mesh({0.02, 0.02, 0.02});
  m.vertices.push_back({0.0, -0.02, 0.02});  // midpoint of the edge between vertices 4 and 5
  m.triangles.emplace_back(4, 8, 5);         // collinear: zero area
  m.triangles.emplace_back(0, 0, 1);         // repeated index
  std::vector<std::string> warnings;
  const ObjectModel model = extract_model(m, "slivers.stl", {}, &warnings);
  EXPECT_EQ(model.mesh.triangles.size(), 12u);
  EXPECT_EQ(model.planes.size(), 6u);
  ASSERT_FALSE(warnings.empty());
  EXPECT_EQ(warnings[0], "slivers.stl: dropped 2 degenerate triangles of 14");
}

TEST(ModelExtractBadInput, AllTrianglesDegenerate) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0.02, 0, 0}};
  m.triangles = {{0, 1, 2}};
  EXPECT_EQ(input_error_message([&] { extract_model(m, "flat.stl"); }),
            "flat.stl: every triangle of the mesh is degenerate (zero area)");
}

TEST(ModelExtractBadInput, WrongUnitsSuggestTheScale) {
  // A 100 mm part read as metres is 100 m long.
  EXPECT_EQ(input_error_message([] {
              extract_model(make_box_mesh({50, 0.01, 0.01}), "part_mm.stl");
            }),
            "part_mm.stl: the part is 100 m across, more than 2 m: wrong units? A mesh in millimetres needs scale: 0.001");
  EXPECT_EQ(input_error_message([] {
              extract_model(make_box_mesh({2e-4, 2e-4, 2e-4}), "tiny.stl");
            }),
            "tiny.stl: the part is 0.0006928 m across, less than 0.001 m: wrong units? A mesh in metres needs scale: 1");
}

TEST(ModelExtractBadInput, OpenMeshWarnsAndIsNoDynamicBody) {
  TriangleMesh m = make_box_mesh({0.02, 0.015, 0.01});
  m.triangles.resize(10);  // one face missing
  std::vector<std::string> warnings;
  ObjectModel model = extract_model(m, "open.stl", {}, &warnings);
  EXPECT_THAT(warnings, ElementsAre("open.stl: mesh is not watertight (open or non-manifold edges): usable for "
                                    "recognition, but a dynamic body needs convex parts"));
  EXPECT_EQ(model.planes.size(), 5u) << "still usable for recognition";
  std::string why;
  EXPECT_FALSE(usable_as_dynamic_body(model, &why));
  EXPECT_EQ(why,
            "open.stl: mesh is not watertight and the model has no convex parts: it cannot be a dynamic body "
            "(add convex_parts to the model file)");
  model.convex_parts.push_back(make_box_mesh({0.02, 0.015, 0.01}));
  EXPECT_TRUE(usable_as_dynamic_body(model, &why));
  EXPECT_EQ(why, "");
}

TEST(ModelExtractBadInput, ClosedMeshIsADynamicBodyWithoutParts) {
  const ObjectModel model = extract_model(make_box_mesh({0.02, 0.02, 0.02}), "cube");
  std::string why = "unchanged";
  EXPECT_TRUE(usable_as_dynamic_body(model, &why));
  EXPECT_EQ(why, "");
}

}  // namespace
}  // namespace binpick
