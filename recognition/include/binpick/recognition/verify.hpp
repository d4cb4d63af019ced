// Hypothesis verification against the depth image (beyond the paper, DESIGN.md §6.7): how much of
// a posed model's camera-facing surface the range image confirms, and how much it contradicts.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace binpick::recognition {

/// Points spread over a model's mesh at about `spacing` m apart (a count per triangle proportional
/// to its area, so the score measures surface, not triangulation), with their outward normals.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> p_O;
  std::vector<Eigen::Vector3d> n_O;
  double spacing = 0.0;
};

/// Throws InputError unless spacing > 0. A model without a mesh gives its boundary box's faces.
SurfaceSamples sample_surface(const ObjectModel& model, double spacing);

/// What the depth image says about the samples that face the camera under X_CO and project into
/// the image. Of those with a measured depth: `inliers` lie within inlier_tol of it, `through`
/// are nearer than the measurement by more than through_margin (the sensor sees through where the
/// object would be: the pose is wrong), the rest are hidden behind something nearer (neutral).
/// A sample counts as `through` only when its whole 3x3 neighbourhood is beyond it too: one rounded
/// across a depth edge onto the far side is no evidence against the pose (measured on ideal heaps).
struct DepthSupport {
  int facing = 0;     ///< samples facing the camera inside the image
  int measured = 0;   ///< of those, with a valid depth
  int inliers = 0;
  int through = 0;
  std::vector<std::int32_t> inlier_pixels;  ///< pixel index (v·width + u) of each inlier, when asked
  [[nodiscard]] double through_fraction() const { return measured > 0 ? static_cast<double>(through) / measured : 0.0; }
};

DepthSupport depth_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                           const CameraIntrinsics& intrinsics, double inlier_tol, double through_margin,
                           bool keep_pixels = false);

}  // namespace binpick::recognition
