#include "binpick/sim/primitive_fit.hpp"

#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace binpick::sim {
namespace {

Pose some_pose() {
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) * Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.01, -0.02, 0.03);
  return X;
}

TEST(PrimitiveFit, RotatedBoxIsABox) {
  const Pose X = some_pose();
  const TriangleMesh box = make_box_mesh({0.03, 0.02, 0.01}).transformed(X);
  const PrimitiveFit fit = fit_primitive(box.vertices, 2e-4);
  ASSERT_EQ(fit.kind, PrimitiveFit::kBox);
  // The same box: the sorted half extents, its centre, and every corner of the fit on the mesh.
  Eigen::Vector3d half = fit.half_extents;
  std::sort(half.data(), half.data() + 3);
  EXPECT_NEAR(half.x(), 0.01, 1e-9);
  EXPECT_NEAR(half.y(), 0.02, 1e-9);
  EXPECT_NEAR(half.z(), 0.03, 1e-9);
  EXPECT_NEAR((fit.X_AP.translation() - X.translation()).norm(), 0.0, 1e-9);
  EXPECT_LT(fit.deviation, 1e-9);
}

TEST(PrimitiveFit, FinePrismIsACylinderOfTheSameVolume) {
  const Pose X = some_pose();
  Pose R = Pose::Identity();
  R.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // axis z -> x
  const TriangleMesh prism = sim_test::make_cylinder_mesh(0.02, 0.035, 32).transformed(X * R);
  const PrimitiveFit fit = fit_primitive(prism.vertices, 2e-4);
  ASSERT_EQ(fit.kind, PrimitiveFit::kCylinder);
  EXPECT_NEAR(fit.half_extents.x(), 0.035, 1e-9);
  // 32 sides: the area of the polygon is pi r^2 (1 - 0.64 %).
  const double area = 16.0 * 0.02 * 0.02 * std::sin(2 * M_PI / 32);
  EXPECT_NEAR(fit.half_extents.y(), std::sqrt(area / M_PI), 1e-7);
  EXPECT_EQ(fit.half_extents.y(), fit.half_extents.z());
  // The cylinder axis is the prism's (P's x axis, up to sign), centred where the prism is.
  const Eigen::Vector3d axis = (X * R).linear().col(2);
  EXPECT_NEAR(std::abs(fit.X_AP.linear().col(0).dot(axis)), 1.0, 1e-9);
  EXPECT_NEAR((fit.X_AP.translation() - X.translation()).norm(), 0.0, 1e-7);
  EXPECT_LT(fit.deviation, 2e-4);
}

TEST(PrimitiveFit, CoarsePrismIsNeither) {
  // An octagonal prism of radius 2 cm is 0.8 mm off its cylinder.
  EXPECT_EQ(fit_primitive(sim_test::make_cylinder_mesh(0.02, 0.035, 8).vertices, 2e-4).kind, PrimitiveFit::kNone);
  // With a tolerance of 1.5 mm it is accepted as one.
  EXPECT_EQ(fit_primitive(sim_test::make_cylinder_mesh(0.02, 0.035, 8).vertices, 1.5e-3).kind, PrimitiveFit::kCylinder);
}

TEST(PrimitiveFit, BoxWithACutCornerIsNeither) {
  TriangleMesh box = make_box_mesh({0.03, 0.02, 0.01});
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : box.vertices) {
    if (p.x() > 0 && p.y() > 0 && p.z() > 0) {
      // The corner cut off 2 mm deep: three points instead of one.
      points.push_back(p - Eigen::Vector3d(0.002, 0, 0));
      points.push_back(p - Eigen::Vector3d(0, 0.002, 0));
      points.push_back(p - Eigen::Vector3d(0, 0, 0.002));
    } else {
      points.push_back(p);
    }
  }
  EXPECT_EQ(fit_primitive(points, 2e-4).kind, PrimitiveFit::kNone);
}

TEST(PrimitiveFit, SkewedHexahedronIsNotABox) {
  // Eight vertices and three face directions, but the faces are not perpendicular (a parallelepiped).
  std::vector<Eigen::Vector3d> points;
  for (int c = 0; c < 8; ++c) {
    const double x = c & 1 ? 0.03 : -0.03, y = c & 2 ? 0.02 : -0.02, z = c & 4 ? 0.01 : -0.01;
    points.emplace_back(x + 0.5 * z, y, z);
  }
  EXPECT_EQ(fit_primitive(points, 2e-4).kind, PrimitiveFit::kNone);
}

TEST(PrimitiveFit, TestCastingPartsAreACylinderAndTwoBoxes) {
  const ObjectModel m = sim_test::make_casting_model();
  ASSERT_EQ(m.convex_parts.size(), 3u);
  EXPECT_EQ(fit_primitive(m.convex_parts[0].vertices, 2e-4).kind, PrimitiveFit::kCylinder);
  EXPECT_EQ(fit_primitive(m.convex_parts[1].vertices, 2e-4).kind, PrimitiveFit::kBox);
  EXPECT_EQ(fit_primitive(m.convex_parts[2].vertices, 2e-4).kind, PrimitiveFit::kBox);
}

TEST(PrimitiveFit, DegenerateInputIsNeither) {
  EXPECT_EQ(fit_primitive({}, 2e-4).kind, PrimitiveFit::kNone);
  EXPECT_EQ(fit_primitive({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, 2e-4).kind, PrimitiveFit::kNone);  // flat
  EXPECT_EQ(fit_primitive(make_box_mesh({0.03, 0.02, 0.01}).vertices, 0.0).kind, PrimitiveFit::kNone);
}

}  // namespace
}  // namespace binpick::sim
