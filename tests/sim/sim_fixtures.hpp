// Test models and scenes for sim tests, built in code (boxes, a casting-like compound of a
// cylinder and two box flanges) so the tests do not depend on models/ being present.
#pragma once

#include "binpick/core/mesh.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/pick_plan.hpp"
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

/// A straight top-down plan onto p_W: approach from 25 cm above, lift `lift` (waypoints every
/// 5 cm, so execution's own sub-sampling is exercised).
inline PickPlan top_down_plan(const Eigen::Vector3d& p_W, double opening, double lift = 0.25) {
  PickPlan plan;
  plan.found = true;
  plan.target = 0;
  plan.jaw_opening = opening;
  plan.X_WG_grasp = top_down_gripper(p_W);
  for (int k = 5; k >= 0; --k) plan.approach.push_back(Waypoint{top_down_gripper(p_W + Eigen::Vector3d(0, 0, 0.05 * k)), {}, {}});
  const int n = static_cast<int>(std::ceil(lift / 0.05 - 1e-9));
  for (int k = 1; k <= n; ++k) plan.lift.push_back(Waypoint{top_down_gripper(p_W + Eigen::Vector3d(0, 0, lift * k / n)), {}, {}});
  return plan;
}

/// A top-down plan (as top_down_plan, the jaw along the grasp axis levelled) at the true grasp of
/// the highest object whose first grasp axis lies within 20° of level, from a world's ground truth
/// (`truth`: its ground_truth()); plan.found is false when there is none.
inline PickPlan level_grasp_plan(const std::vector<binpick::ObjectModel>& models, const std::vector<Pose>& X_WO_in_bin,
                                 const std::vector<int>& model_of, double lift = 0.25) {
  int best = -1;
  for (std::size_t i = 0; i < X_WO_in_bin.size(); ++i) {
    const ObjectModel& m = models[static_cast<std::size_t>(model_of[i])];
    if (m.grasps.empty() || std::abs((X_WO_in_bin[i].linear() * m.grasps[0].jaw_axis_O()).z()) > 0.34) continue;
    if (best < 0 || X_WO_in_bin[i].translation().z() > X_WO_in_bin[static_cast<std::size_t>(best)].translation().z())
      best = static_cast<int>(i);
  }
  PickPlan plan;
  if (best < 0) return plan;
  const Pose& X_WO = X_WO_in_bin[static_cast<std::size_t>(best)];
  const GraspPoint& g = models[static_cast<std::size_t>(model_of[static_cast<std::size_t>(best)])].grasps[0];
  Eigen::Vector3d jaw = X_WO.linear() * g.jaw_axis_O();
  jaw.z() = 0;
  jaw.normalize();
  plan = top_down_plan(X_WO * g.center_O(), g.jaw_opening, lift);
  const auto aim = [&](Waypoint& wp) {
    wp.X_WG.linear().col(1) = jaw;
    wp.X_WG.linear().col(0) = jaw.cross(Eigen::Vector3d(0, 0, -1));
  };
  for (auto& wp : plan.approach) aim(wp);
  for (auto& wp : plan.lift) aim(wp);
  plan.X_WG_grasp = plan.approach.back().X_WG;
  return plan;
}

/// A model made of axis-aligned boxes (given by their min and max corners, disjoint, so the
/// appended mesh is a closed solid), each its own convex part.
inline ObjectModel make_boxes_model(const std::string& name,
                                    const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& boxes, double mass) {
  ObjectModel m;
  m.name = name;
  m.mass = mass;
  Aabb all;
  for (const auto& [lo, hi] : boxes) {
    const TriangleMesh box = translated(make_box_mesh(0.5 * (hi - lo)), 0.5 * (lo + hi));
    m.convex_parts.push_back(box);
    m.mesh.append(box);
    all.extend(lo);
    all.extend(hi);
  }
  m.boundary_box.X_AB.translation() = all.center();
  m.boundary_box.half_extents = 0.5 * all.size();
  m.symmetries = {Eigen::Matrix3d::Identity()};
  m.diameter = all.size().norm();
  return m;
}

/// Two cast frames that hook into each other (layout: both at the world origin, on the floor).
/// The frame (index 0) lies flat on four feet: bars 10 mm square around a 60 x 40 mm window, 15 mm
/// above the floor. The hook (index 1) stands in the xz plane through that window: two uprights
/// and a top bar (its grasp, jaw across y) on a 100 mm foot bar lying under the frame's short
/// bars, so lifting the hook lifts the frame after 5 mm.
inline std::vector<ObjectModel> make_hooked_frames() {
  using V = Eigen::Vector3d;
  ObjectModel frame = make_boxes_model("test_frame",
                                       {{V(-0.04, -0.03, 0.015), V(0.04, -0.02, 0.025)},
                                        {V(-0.04, 0.02, 0.015), V(0.04, 0.03, 0.025)},
                                        {V(-0.04, -0.02, 0.015), V(-0.03, 0.02, 0.025)},
                                        {V(0.03, -0.02, 0.015), V(0.04, 0.02, 0.025)},
                                        {V(-0.04, -0.03, 0.0), V(-0.03, -0.02, 0.015)},
                                        {V(0.03, -0.03, 0.0), V(0.04, -0.02, 0.015)},
                                        {V(-0.04, 0.02, 0.0), V(-0.03, 0.03, 0.015)},
                                        {V(0.03, 0.02, 0.0), V(0.04, 0.03, 0.015)}},
                                       0.15);
  ObjectModel hook = make_boxes_model("test_hook",
                                      {{V(-0.05, -0.015, 0.0), V(0.05, 0.015, 0.01)},
                                       {V(-0.025, -0.005, 0.01), V(-0.015, 0.005, 0.07)},
                                       {V(0.015, -0.005, 0.01), V(0.025, 0.005, 0.07)},
                                       {V(-0.025, -0.005, 0.07), V(0.025, 0.005, 0.08)}},
                                      0.15);
  GraspPoint g;
  g.contact_a_O = {0, -0.005, 0.075};
  g.contact_b_O = {0, 0.005, 0.075};
  g.jaw_opening = 0.03;
  hook.grasps = {g};
  return {frame, hook};
}

}  // namespace binpick::sim_test
