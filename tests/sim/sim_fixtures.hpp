// Test models and scenes for sim tests, built in code (boxes, a casting-like compound of a
// cylinder and two box flanges) so the tests do not depend on models/ being present.
#pragma once

#include "binpick/core/mesh.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <map>
#include <set>

namespace binpick::sim_test {

/// Closed, outward prism approximating a cylinder along z through the origin.
inline TriangleMesh make_cylinder_mesh(double radius, double half_length, int segments = 24) {
  TriangleMesh m;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), -half_length);
    m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), half_length);
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -half_length);
  m.vertices.emplace_back(0, 0, half_length);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(2 * i, 2 * j, 2 * j + 1);
    m.triangles.emplace_back(2 * i, 2 * j + 1, 2 * i + 1);
    m.triangles.emplace_back(bottom, 2 * j, 2 * i);
    m.triangles.emplace_back(bottom + 1, 2 * i + 1, 2 * j + 1);
  }
  return m;
}

/// Closed outward surface of a set of cubic voxels (integer cells, edge `size`): non-convex shapes.
inline TriangleMesh make_voxel_mesh(const std::vector<std::array<int, 3>>& cells, double size) {
  const std::set<std::array<int, 3>> filled(cells.begin(), cells.end());
  TriangleMesh m;
  std::map<std::array<int, 3>, int> index;
  const auto vertex = [&](std::array<int, 3> g) {
    auto [it, inserted] = index.try_emplace(g, static_cast<int>(m.vertices.size()));
    if (inserted) m.vertices.emplace_back(g[0] * size, g[1] * size, g[2] * size);
    return it->second;
  };
  for (const auto& c : cells) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int dir = -1; dir <= 1; dir += 2) {
        std::array<int, 3> n = c;
        n[static_cast<std::size_t>(axis)] += dir;
        if (filled.count(n)) continue;
        // The face at c[axis] + (dir > 0), spanned by the two other axes, wound outwards.
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<int, 3> o = c;
        o[static_cast<std::size_t>(axis)] += dir > 0 ? 1 : 0;
        std::array<int, 3> a = o, b = o, d = o;
        a[static_cast<std::size_t>(u)] += 1;
        b[static_cast<std::size_t>(u)] += 1;
        b[static_cast<std::size_t>(v)] += 1;
        d[static_cast<std::size_t>(v)] += 1;
        const int i0 = vertex(o), i1 = vertex(a), i2 = vertex(b), i3 = vertex(d);
        if (dir > 0) {
          m.triangles.emplace_back(i0, i1, i2);
          m.triangles.emplace_back(i0, i2, i3);
        } else {
          m.triangles.emplace_back(i0, i2, i1);
          m.triangles.emplace_back(i0, i3, i2);
        }
      }
    }
  }
  return m;
}

inline TriangleMesh translated(const TriangleMesh& m, const Eigen::Vector3d& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return m.transformed(X);
}

/// A box object with a grasp across y and the box's 8 symmetries (rotations by pi about each axis).
inline ObjectModel make_box_model(const Eigen::Vector3d& half = {0.03, 0.02, 0.015}, double mass = 0.1) {
  ObjectModel m;
  m.name = "test_box";
  m.mesh = make_box_mesh(half);
  m.convex_parts = {m.mesh};
  m.mass = mass;
  m.boundary_box.half_extents = half;
  GraspPoint g;
  g.contact_a_O = {0, -half.y(), 0};
  g.contact_b_O = {0, half.y(), 0};
  g.jaw_opening = 2 * half.y() + 0.02;
  m.grasps = {g};
  m.symmetries = {Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, -1, -1).asDiagonal(), Eigen::Vector3d(-1, 1, -1).asDiagonal(),
                  Eigen::Vector3d(-1, -1, 1).asDiagonal()};
  m.diameter = 2 * half.norm();
  return m;
}

/// Casting-like part: a cylinder (axis x) on a rectangular base flange; three convex parts.
inline ObjectModel make_casting_model() {
  ObjectModel m;
  m.name = "test_casting";
  Pose R = Pose::Identity();
  R.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const TriangleMesh cylinder = translated(make_cylinder_mesh(0.018, 0.03, 20).transformed(R), {0, 0, 0.01});
  const TriangleMesh base = translated(make_box_mesh({0.035, 0.025, 0.006}), {0, 0, -0.006});
  const TriangleMesh rib = translated(make_box_mesh({0.006, 0.025, 0.01}), {0.029, 0, 0.008});
  m.convex_parts = {cylinder, base, rib};
  m.mesh = cylinder;
  m.mesh.append(base);
  m.mesh.append(rib);
  m.mass = 0.12;
  m.boundary_box.X_AB.translation() = Eigen::Vector3d(0, 0, 0.008);
  m.boundary_box.half_extents = {0.035, 0.025, 0.02};
  GraspPoint g;
  g.contact_a_O = {0, -0.018, 0.01};
  g.contact_b_O = {0, 0.018, 0.01};
  g.jaw_opening = 0.056;
  m.grasps = {g};
  m.symmetries = {Eigen::Matrix3d::Identity()};
  m.diameter = 0.09;
  return m;
}

inline Scene make_scene(int count, LayoutKind layout = LayoutKind::kHeap) {
  Scene s;
  s.name = "sim-test";
  s.objects = {ObjectSpec{"test.yaml", count}};
  s.drop.layout = layout;
  return s;
}

/// Top-down gripper pose (z_G = -z_W) with the jaw axis along world y, centred at p_W.
inline Pose top_down_gripper(const Eigen::Vector3d& p_W) {
  Pose X = Pose::Identity();
  X.linear().col(0) = Eigen::Vector3d(-1, 0, 0);
  X.linear().col(1) = Eigen::Vector3d(0, 1, 0);
  X.linear().col(2) = Eigen::Vector3d(0, 0, -1);
  X.translation() = p_W;
  return X;
}

}  // namespace binpick::sim_test
