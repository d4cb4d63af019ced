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
std::string extract_error(F&& f) {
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

// A 40 × 10 mm (y × z) bar profile, 30 mm long in x, with a groove `width` wide and 1 mm deep
// across its top face.
TriangleMesh grooved_bar(double width) {
  const double w = 0.5 * width;
  return make_prism_mesh(
      {{-0.020, -0.005}, {0.020, -0.005}, {0.020, 0.005}, {w, 0.005}, {w, 0.004}, {-w, 0.004}, {-w, 0.005}, {-0.020, 0.005}},
      0.015);
}

// A 40 × 20 mm profile, 30 mm long in x unless given, whose +y +z corner is rounded with `radius`
// (16 facets over the quarter turn).
TriangleMesh rounded_corner_bar(double radius, double length = 0.030) {
  std::vector<Eigen::Vector2d> profile{{-0.020, -0.010}, {0.020, -0.010}};
  for (int k = 0; k <= 16; ++k) {
    const double a = 0.5 * M_PI * k / 16;
    profile.emplace_back(0.020 - radius + radius * std::cos(a), 0.010 - radius + radius * std::sin(a));
  }
  profile.emplace_back(-0.020, 0.010);
  return make_prism_mesh(profile, 0.5 * length);
}

int planes_facing(const MeshFeatures& f, const Eigen::Vector3d& n) {
  int k = 0;
  for (const auto& p : f.planes) k += p.normal_O.dot(n) > 0.999 ? 1 : 0;
  return k;
}

TEST(ModelExtract, AFaceSplitByAOneMillimetreGrooveIsOneFeature) {
  const TriangleMesh mesh = grooved_bar(0.001);
  const MeshFeatures f = extract_features(mesh);
  // Top (both halves), bottom, two sides, two ends; the groove's walls and floor are 1 mm slivers.
  ASSERT_EQ(f.planes.size(), 6u);
  EXPECT_EQ(f.merged_faces, 1);
  ASSERT_EQ(planes_facing(f, Eigen::Vector3d::UnitZ()), 1);
  const PlanarFeature& top = f.planes[1];  // 39 × 30 mm, after the bottom's 40 × 30
  EXPECT_NEAR(top.normal_O.z(), 1.0, 1e-12);
  EXPECT_NEAR(top.offset, 0.005, 1e-12);
  EXPECT_NEAR(top.area, 0.039 * 0.030, 1e-12) << "the true area, not the rectangle's";
  EXPECT_NEAR(2 * top.rect_half_u, 0.040, 1e-12) << "the rectangle covers both halves";
  EXPECT_NEAR(2 * top.rect_half_v, 0.030, 1e-12);
  EXPECT_NEAR(top.centroid_O.y(), 0.0, 1e-12);
  expect_rectangles_cover_faces(mesh, f);
}

TEST(ModelExtract, CoplanarFacesFurtherApartThanTheGapStaySplit) {
  // A 5 mm slot is wider than coplanar_gap (3 mm): the range finder sees two faces there too, and
  // the slot's floor (5 mm wide now, 1 mm down) is a third.
  const MeshFeatures wide = extract_features(grooved_bar(0.005));
  EXPECT_EQ(planes_facing(wide, Eigen::Vector3d::UnitZ()), 3);
  EXPECT_EQ(wide.merged_faces, 0);
  // A gap tolerance below the groove's width keeps the 1 mm groove's halves apart as well.
  ModelExtractParams tight;
  tight.coplanar_gap = 0.0005;
  EXPECT_EQ(planes_facing(extract_features(grooved_bar(0.001), tight), Eigen::Vector3d::UnitZ()), 2);
  // The groove's floor is 1 mm below the face: never the same plane, whatever the gap.
  ModelExtractParams loose;
  loose.coplanar_gap = 0.01;
  loose.min_plane_width = 0.0;
  loose.min_plane_area = 0.0;
  const MeshFeatures all = extract_features(grooved_bar(0.001), loose);
  EXPECT_EQ(planes_facing(all, Eigen::Vector3d::UnitZ()), 2) << "the face and the groove floor";
}

TEST(ModelExtract, AFilletIsNoCylinderButARoundedCornerOfRealSizeIs) {
  // r 2 mm: below the smallest radius recognition fits; its facets are no features either.
  const MeshFeatures fillet = extract_features(rounded_corner_bar(0.002));
  EXPECT_TRUE(fillet.cylinders.empty());
  EXPECT_EQ(fillet.fillets, 1);
  EXPECT_NEAR(fillet.fillet_area, 0.030 * 0.5 * M_PI * 0.002, 2e-6);
  EXPECT_EQ(fillet.planes.size(), 6u);
  // r 12 mm over a quarter turn: an arc 19 mm wide that a range finder fits.
  const MeshFeatures round = extract_features(rounded_corner_bar(0.012));
  ASSERT_EQ(round.cylinders.size(), 1u);
  EXPECT_EQ(round.fillets, 0);
  EXPECT_NEAR(round.cylinders[0].radius, 0.012, 1e-4);
  EXPECT_NEAR(std::abs(round.cylinders[0].axis_O.x()), 1.0, 1e-9);
  EXPECT_TRUE(round.cylinders[0].convex);
  // Radius 6 mm: large enough to fit, its quarter-turn arc 9.4 mm wide: kept unless min_cylinder_width is larger.
  EXPECT_EQ(extract_features(rounded_corner_bar(0.006)).cylinders.size(), 1u);
  ModelExtractParams wide;
  wide.min_cylinder_width = 0.010;
  EXPECT_TRUE(extract_features(rounded_corner_bar(0.006), wide).cylinders.empty());
  // The r 12 mm round on a part 6 mm long is a band shorter than the normal window: no cylinder.
  const MeshFeatures band = extract_features(rounded_corner_bar(0.012, 0.006));
  EXPECT_TRUE(band.cylinders.empty());
  EXPECT_EQ(band.fillets, 1);
  // The casting's Ø40 mm cylinder is still one.
  EXPECT_EQ(extract_features(make_casting_model().mesh).cylinders.size(), 1u);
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
  EXPECT_EQ(extract_error([] { extract_model(TriangleMesh{}, "empty.stl"); }), "empty.stl: mesh has no triangles");
}

TEST(ModelExtractBadInput, NanVertex) {
  TriangleMesh m = make_box_mesh({0.02, 0.02, 0.02});
  m.vertices[3].y() = std::nan("");
  EXPECT_EQ(extract_error([&] { extract_model(m, "nan.stl"); }), "nan.stl: vertex 3 is not finite (0.02, nan, -0.02)");
}

TEST(ModelExtractBadInput, IndexOutOfRange) {
  TriangleMesh m = make_box_mesh({0.02, 0.02, 0.02});
  m.triangles[5][2] = 8;
  EXPECT_EQ(extract_error([&] { extract_model(m, "bad.stl"); }),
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
  EXPECT_EQ(extract_error([&] { extract_model(m, "flat.stl"); }),
            "flat.stl: every triangle of the mesh is degenerate (zero area)");
}

TEST(ModelExtractBadInput, WrongUnitsSuggestTheScale) {
  // A 100 mm part read as metres is 100 m long.
  EXPECT_EQ(extract_error([] {
              extract_model(make_box_mesh({50, 0.01, 0.01}), "part_mm.stl");
            }),
            "part_mm.stl: the part is 100 m across, more than 2 m: wrong units? A mesh in millimetres needs scale: 0.001");
  EXPECT_EQ(extract_error([] {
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
