// Internals of depth_support() (verify.cpp), shared with its test: two surface samples posed and
// tested for facing the camera at once, bit for bit as Eigen evaluates them one at a time.
#pragma once

#include <Eigen/Core>

namespace binpick::recognition::detail {

/// Two samples i, j under (R, t): p = R·p_O + t and the facing dot (R·n_O)·p, each lane exactly
/// the double Eigen computes for `R * p_O + t` and `(R * n_O).dot(p)` (same products, same order
/// of the sums: rows 0-1 column by column, row 2 as x + (y + z), dot as (x + y) + z). Two lanes in
/// one SIMD register halve the arithmetic of verification's hot loop; the test checks the bits.
struct PosedPair {
  Eigen::Array2d x, y, z, facing_dot;
};

inline PosedPair pose_pair(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& p_i,
                           const Eigen::Vector3d& p_j, const Eigen::Vector3d& n_i, const Eigen::Vector3d& n_j) {
  using A = Eigen::Array2d;
  const A x(p_i.x(), p_j.x()), y(p_i.y(), p_j.y()), z(p_i.z(), p_j.z());
  const A a(n_i.x(), n_j.x()), b(n_i.y(), n_j.y()), c(n_i.z(), n_j.z());
  PosedPair q;
  q.x = ((R(0, 0) * x + R(0, 1) * y) + R(0, 2) * z) + t.x();
  q.y = ((R(1, 0) * x + R(1, 1) * y) + R(1, 2) * z) + t.y();
  q.z = (R(2, 0) * x + (R(2, 1) * y + R(2, 2) * z)) + t.z();
  const A nx = (R(0, 0) * a + R(0, 1) * b) + R(0, 2) * c;
  const A ny = (R(1, 0) * a + R(1, 1) * b) + R(1, 2) * c;
  const A nz = R(2, 0) * a + (R(2, 1) * b + R(2, 2) * c);
  q.facing_dot = (nx * q.x + ny * q.y) + nz * q.z;
  return q;
}

}  // namespace binpick::recognition::detail
