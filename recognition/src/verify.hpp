// Hypothesis verification against the depth image (beyond the paper, DESIGN.md §6.7): how much of
// a posed model's camera-facing surface the range image confirms, and how much it contradicts.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace binpick::recognition {

/// A run of consecutive samples [begin, end) with like normals, bounded for a facing test of the
/// whole run: every point within `radius` of `centre_O`, every normal within `cone` (chord length)
/// of the unit `normal_O`.
struct SampleGroup {
  std::uint32_t begin = 0, end = 0;
  Eigen::Vector3d centre_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_O = Eigen::Vector3d::UnitZ();
  double radius = 0.0, cone = 0.0;
  double centre_norm = 0.0;  ///< |centre_O|
};

/// Points spread over a model's mesh at about `spacing` m apart (a count per triangle proportional
/// to its area, so the score measures surface, not triangulation), with their outward normals,
/// ordered by normal direction and then place (sample_surface()). `groups`, when not empty, cover the samples in order
/// (group_samples()); depth_support() then skips a run that provably faces away from the camera as a whole, with the same result.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> p_O;
  std::vector<Eigen::Vector3d> n_O;
  double spacing = 0.0;
  std::vector<SampleGroup> groups;
  /// The same samples as columns for the vector builds of depth_support(): x, y, z of p_O, then of
  /// n_O, each `column_stride` long (zero-padded so a full vector load past the last sample stays
  /// inside). Filled by group_samples(); used only while column_count == p_O.size() (else the
  /// portable path runs), so a set changed afterwards must be grouped again, like `groups`.
  std::vector<double> columns;
  std::size_t column_count = 0, column_stride = 0;
};

/// Fills s.groups: runs of at most 64 consecutive samples whose normals lie within about 0.25 rad
/// of the run's first and points within 4 cm of it (a face or a few facets of a curved one); and
/// s.columns.
void group_samples(SurfaceSamples& s);

/// Throws InputError unless spacing > 0. A model without a mesh gives its boundary box's faces.
SurfaceSamples sample_surface(const ObjectModel& model, double spacing);

/// What the depth image says about the samples that face the camera under X_CO and project into
/// the image. Of those with a measured depth: `inliers` lie within inlier_tol of it, `through`
/// are nearer than the measurement by more than through_margin (the sensor sees through where the
/// object would be: the pose is wrong), the rest are hidden behind something nearer (neutral).
/// A sample counts as `through` only when its whole 3x3 neighbourhood is beyond it too: one rounded
/// across a depth edge onto the far side is no evidence against the pose (measured on ideal heaps).
struct DepthSupport {
  int facing = 0;    ///< samples facing the camera inside the image
  int measured = 0;  ///< of those, with a valid depth
  int inliers = 0;
  int through = 0;
  std::vector<std::int32_t> inlier_pixels;  ///< pixel index (v·width + u) of each inlier, when asked
  [[nodiscard]] double through_fraction() const { return measured > 0 ? static_cast<double>(through) / measured : 0.0; }
};

DepthSupport depth_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                           const CameraIntrinsics& intrinsics, double inlier_tol, double through_margin,
                           bool keep_pixels = false);

}  // namespace binpick::recognition
