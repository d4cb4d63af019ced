// Poses, oriented boxes and small geometric helpers shared by all modules.
// Poses are named by frames: X_AB is the pose of frame B in frame A (Drake convention).
#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace binpick {

/// A rigid transform X_AB (rotation + translation, no scale).
using Pose = Eigen::Isometry3d;

/// An oriented box: centre and axes given by X_AB (box frame B), half extents along B's axes.
struct OrientedBox {
  Pose X_AB = Pose::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();

  /// The box expressed in another frame: X_CA * box.
  [[nodiscard]] OrientedBox transformed(const Pose& X_CA) const { return {X_CA * X_AB, half_extents}; }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p_A, double tolerance = 0.0) const;
  [[nodiscard]] double volume() const { return 8.0 * half_extents.prod(); }
};

/// Axis-aligned bounding box.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  [[nodiscard]] bool empty() const { return (min.array() > max.array()).any(); }
  [[nodiscard]] Eigen::Vector3d size() const { return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
  [[nodiscard]] Eigen::Vector3d center() const { return 0.5 * (min + max); }
};

/// Pose from translation (m) and roll-pitch-yaw (rad, extrinsic X then Y then Z).
Pose pose_from_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

/// Angle (rad) of the rotation R_a^T R_b.
double rotation_angle_between(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

/// Any unit vector orthogonal to `n` (n need not be unit, must be non-zero).
Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& n);

/// Human-readable "[x y z | rx ry rz]" (translation m, rotation vector rad) for logs and errors.
std::string to_string(const Pose& X);

/// 2-D convex hull (Andrew's monotone chain): counter-clockwise, no collinear or repeated points.
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> points);

/// True when every coefficient of the pose is finite and its rotation is orthonormal within tol.
bool is_valid_pose(const Pose& X, double tol = 1e-6);

}  // namespace binpick
