// Scene features from an organized range image (paper §4, DESIGN.md §6.1): per-pixel normals,
// planar regions and cylindrical regions, all in the camera frame C.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/recognition_params.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::recognition {

/// A planar region seen in the image. n·p = offset for p on the plane; n points towards the
/// camera (n·centroid < 0). The covering rectangle is the oriented rectangle, in the plane, that
/// covers the region's points (min-area, PCA-aligned is acceptable).
struct ScenePlane {
  Eigen::Vector3d normal_C = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  Eigen::Vector3d centroid_C = Eigen::Vector3d::Zero();
  double area = 0.0;  ///< m², sum of the pixels' footprints on the plane
  double rms = 0.0;   ///< m, inlier RMS distance to the plane
  int pixel_count = 0;
  Eigen::Vector3d rect_center_C = Eigen::Vector3d::Zero();
  Eigen::Vector3d rect_axis_u_C = Eigen::Vector3d::UnitX();
  Eigen::Vector3d rect_axis_v_C = Eigen::Vector3d::UnitY();
  double rect_half_u = 0.0;
  double rect_half_v = 0.0;
};

/// A cylindrical region: axis through center_C (the middle of the seen extent) along axis_C.
struct SceneCylinder {
  Eigen::Vector3d axis_C = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d center_C = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double half_length = 0.0;
  double area = 0.0;
  double rms = 0.0;
  int pixel_count = 0;
};

struct SceneFeatures {
  std::vector<ScenePlane> planes;
  std::vector<SceneCylinder> cylinders;
  /// Per pixel: -1 = no feature, 0..P-1 = plane index, P.. = P + cylinder index.
  std::vector<int> region;
  int width = 0;
  int height = 0;
  /// The cloud the regions were segmented on (2×2-binned for full-size images: cloud_step 2), in
  /// the camera frame, with its normals (towards the camera; NaN where unknown). Kept only when
  /// extract_features() is asked to (the point-pair votes read it).
  int cloud_width = 0, cloud_height = 0, cloud_step = 1;
  std::vector<Eigen::Vector3f> cloud_points, cloud_normals;
  double normals_ms = 0.0;  ///< time spent on normals
  double regions_ms = 0.0;  ///< time spent on segmentation and fitting
};

/// Extracts planes and cylinders. An all-NaN image gives no features (not an error). Images of at
/// least 128×96 pixels are segmented on 2×2 cells (normals from full-resolution pixels); `region`,
/// pixel counts, areas, covering rectangles and RMS are still given for full-resolution pixels.
/// Throws InputError when the image size does not match the intrinsics.
/// `keep_cloud` keeps the segmented cloud and its normals in the result.
SceneFeatures extract_features(const DepthImage& depth, const CameraIntrinsics& intrinsics, const RecognitionParams& params,
                               bool keep_cloud = false);

/// Per-pixel unit normals in C pointing towards the camera (NaN where unknown).
std::vector<Eigen::Vector3f> estimate_normals(const DepthImage& depth, const CameraIntrinsics& intrinsics, int half_window);

}  // namespace binpick::recognition
