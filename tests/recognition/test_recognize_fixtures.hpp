// Hand-made object models and synthetic scene features with known answers for the recognition
// tests (pairs, voting, peaks, positions, possible objects, evaluation).
#pragma once

#include "binpick/core/mesh.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/recognition/features.hpp"
#include "../../recognition/src/pairs.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace binpick::recognition::testing {

inline PlanarFeature make_face(const Eigen::Vector3d& n, const Eigen::Vector3d& rect_center, const Eigen::Vector3d& u, double hu,
                               double hv, double area = -1.0, const Eigen::Vector3d& centroid = Eigen::Vector3d::Constant(NAN)) {
  PlanarFeature f;
  f.normal_O = n.normalized();
  f.offset = f.normal_O.dot(rect_center);
  f.rect_center_O = rect_center;
  f.rect_axis_u_O = u.normalized();
  f.rect_axis_v_O = f.normal_O.cross(f.rect_axis_u_O);
  f.rect_half_u = hu;
  f.rect_half_v = hv;
  f.area = area > 0.0 ? area : 4.0 * hu * hv;
  f.centroid_O = std::isnan(centroid.x()) ? rect_center : centroid;
  return f;
}

inline void finish_model(ObjectModel& m) {
  m.pairs = make_feature_pairs(m);
  m.diameter = m.mesh.diameter();
  const Aabb box = m.mesh.bounding_box();
  m.boundary_box.X_AB = Pose::Identity();
  m.boundary_box.X_AB.translation() = box.center();
  m.boundary_box.half_extents = 0.5 * box.size();
}

inline Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// A box with half extents h. `symmetric` declares its four-element rotation group (identity and
/// half turns about x, y, z).
inline ObjectModel make_box_model(const Eigen::Vector3d& h, bool symmetric) {
  ObjectModel m;
  m.name = "box";
  using V = Eigen::Vector3d;
  m.planes = {make_face(V::UnitZ(), V(0, 0, h.z()), V::UnitX(), h.x(), h.y()),
              make_face(-V::UnitZ(), V(0, 0, -h.z()), V::UnitX(), h.x(), h.y()),
              make_face(V::UnitX(), V(h.x(), 0, 0), V::UnitY(), h.y(), h.z()),
              make_face(-V::UnitX(), V(-h.x(), 0, 0), V::UnitY(), h.y(), h.z()),
              make_face(V::UnitY(), V(0, h.y(), 0), V::UnitZ(), h.z(), h.x()),
              make_face(-V::UnitY(), V(0, -h.y(), 0), V::UnitZ(), h.z(), h.x())};
  m.mesh = make_box_mesh(h);
  m.symmetries = {Eigen::Matrix3d::Identity()};
  if (symmetric)
    for (int k = 0; k < 3; ++k) m.symmetries.push_back(rot(V::Unit(k), M_PI));
  finish_model(m);
  return m;
}

/// A cube with its 24 rotational symmetries.
inline ObjectModel make_cube_model(double half) {
  ObjectModel m = make_box_model(Eigen::Vector3d::Constant(half), false);
  m.name = "cube";
  m.symmetries.clear();
  // All signed permutation matrices with determinant +1.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) S(r, p[r]) = (s >> r & 1) ? -1.0 : 1.0;
      if (S.determinant() > 0) m.symmetries.push_back(S);
    }
  finish_model(m);
  return m;
}

/// An L-shaped block (no rotational symmetry): a tall part x in [-0.05,-0.01], z in [-0.02,0.03]
/// and a short part x in [-0.01,0.05], z in [-0.02,0], both y in [-0.03,0.03]. Eight planes, with
/// two pairs of parallel faces at different offsets (the two tops, the riser and the right end).
inline ObjectModel make_l_block_model() {
  using V = Eigen::Vector3d;
  ObjectModel m;
  m.name = "l_block";
  const double front_area = 0.04 * 0.05 + 0.06 * 0.02;
  const V front_centroid_xz((-0.03 * 0.002 + 0.02 * 0.0012) / front_area, 0.0, (0.005 * 0.002 - 0.01 * 0.0012) / front_area);
  m.planes = {make_face(-V::UnitZ(), V(0, 0, -0.02), V::UnitX(), 0.05, 0.03),       // bottom
              make_face(V::UnitZ(), V(-0.03, 0, 0.03), V::UnitX(), 0.02, 0.03),     // top, tall part
              make_face(V::UnitZ(), V(0.02, 0, 0.0), V::UnitX(), 0.03, 0.03),       // top, short part
              make_face(-V::UnitX(), V(-0.05, 0, 0.005), V::UnitZ(), 0.025, 0.03),  // left end
              make_face(V::UnitX(), V(-0.01, 0, 0.015), V::UnitZ(), 0.015, 0.03),   // riser
              make_face(V::UnitX(), V(0.05, 0, -0.01), V::UnitZ(), 0.01, 0.03),     // right end
              make_face(-V::UnitY(), V(0, -0.03, 0.005), V::UnitX(), 0.05, 0.025, front_area,
                        V(front_centroid_xz.x(), -0.03, front_centroid_xz.z())),  // front (L)
              make_face(V::UnitY(), V(0, 0.03, 0.005), V::UnitX(), 0.05, 0.025, front_area,
                        V(front_centroid_xz.x(), 0.03, front_centroid_xz.z()))};  // back (L)
  TriangleMesh tall = make_box_mesh(V(0.02, 0.03, 0.025));
  Pose X = Pose::Identity();
  X.translation() = V(-0.03, 0, 0.005);
  TriangleMesh mesh = tall.transformed(X);
  X.translation() = V(0.02, 0, -0.01);
  mesh.append(make_box_mesh(V(0.03, 0.03, 0.01)).transformed(X));
  m.mesh = mesh;
  m.symmetries = {Eigen::Matrix3d::Identity()};
  finish_model(m);
  return m;
}

/// The scene plane a model face produces when fully visible under X_CO.
inline ScenePlane scene_plane_of(const PlanarFeature& f, const Pose& X_CO) {
  ScenePlane s;
  const Eigen::Matrix3d R = X_CO.linear();
  s.normal_C = R * f.normal_O;
  s.centroid_C = X_CO * f.centroid_O;
  s.offset = s.normal_C.dot(s.centroid_C);
  s.area = f.area;
  s.rect_center_C = X_CO * f.rect_center_O;
  s.rect_axis_u_C = R * f.rect_axis_u_O;
  s.rect_axis_v_C = R * f.rect_axis_v_O;
  s.rect_half_u = f.rect_half_u;
  s.rect_half_v = f.rect_half_v;
  s.pixel_count = 500;
  return s;
}

/// Appends every face of the model that faces the camera (at the origin of C) under X_CO.
inline int add_visible_planes(const ObjectModel& model, const Pose& X_CO, SceneFeatures& scene, int max_faces = 99) {
  int n = 0;
  for (const auto& f : model.planes) {
    if (f.ignore || n >= max_faces) continue;
    const ScenePlane s = scene_plane_of(f, X_CO);
    if (s.normal_C.dot(s.centroid_C) < -1e-9 * s.centroid_C.norm()) {
      scene.planes.push_back(s);
      ++n;
    }
  }
  return n;
}

/// Appends two visible, non-parallel faces of the model under X_CO (an object seen on two faces only).
inline int add_two_visible_planes(const ObjectModel& model, const Pose& X_CO, SceneFeatures& scene) {
  SceneFeatures all;
  add_visible_planes(model, X_CO, all);
  for (std::size_t i = 0; i < all.planes.size(); ++i)
    for (std::size_t j = i + 1; j < all.planes.size(); ++j)
      if (std::abs(all.planes[i].normal_C.dot(all.planes[j].normal_C)) < 0.9) {
        scene.planes.push_back(all.planes[i]);
        scene.planes.push_back(all.planes[j]);
        return 2;
      }
  return 0;
}

/// Uniformly distributed rotation (Shoemake) from the seeded generator.
inline Eigen::Matrix3d random_rotation(Rng& rng) {
  const double u1 = uniform01(rng), u2 = uniform01(rng), u3 = uniform01(rng);
  const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(2 * M_PI * u3), std::sqrt(1 - u1) * std::sin(2 * M_PI * u2),
                             std::sqrt(1 - u1) * std::cos(2 * M_PI * u2), std::sqrt(u1) * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

inline Pose make_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

}  // namespace binpick::recognition::testing
