// Pinhole camera: intrinsics with projection/back-projection, and the camera pose in the world.
// Frame C follows OpenCV: x right, y down, z forward along the optical axis.
#pragma once

#include "binpick/core/geometry.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <optional>

namespace binpick {

/// Pinhole intrinsics in pixels. Pixel (u, v) has its centre at integer coordinates.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 1000.0;
  double fy = 1000.0;
  double cx = 319.5;
  double cy = 239.5;

  /// Projects p_CQ (z > 0) to pixel coordinates.
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p_CQ) const {
    return {fx * p_CQ.x() / p_CQ.z() + cx, fy * p_CQ.y() / p_CQ.z() + cy};
  }
  /// The point at z-depth `z` seen at pixel (u, v).
  [[nodiscard]] Eigen::Vector3d back_project(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }
  /// Throws InputError (naming `where`) unless sizes are 1..16384, fx, fy > 0 and finite, and the
  /// principal point lies inside the image.
  void validate(const std::string& where) const;
};

/// A camera: intrinsics and the pose of the camera frame C in the world W.
struct Camera {
  CameraIntrinsics intrinsics;
  Pose X_WC = Pose::Identity();
};

/// A camera looking straight down from `height` above the world origin, image x along world +x
/// (so camera y points along world -y and z along world -z).
Pose camera_pose_looking_down(const Eigen::Vector3d& p_WC);

}  // namespace binpick
