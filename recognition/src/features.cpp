// extract_features(): input checks, then normals -> planes -> cylinders, each stage timed.
#include "features_detail.hpp"

#include "binpick/core/error.hpp"

#include <chrono>
#include <cmath>
#include <string>

namespace binpick::recognition {

namespace detail {

void validate_depth_for_features(const DepthImage& depth, const CameraIntrinsics& K) {
  if (depth.width != K.width || depth.height != K.height) {
    throw InputError("depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                     " but the camera intrinsics are " + std::to_string(K.width) + "x" + std::to_string(K.height));
  }
  const std::size_t expected = static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height);
  if (depth.depth.size() != expected) {
    throw InputError("depth image " + std::to_string(depth.width) + "x" + std::to_string(depth.height) + " holds " +
                     std::to_string(depth.depth.size()) + " values, expected " + std::to_string(expected));
  }
  K.validate("camera intrinsics");
}

}  // namespace detail

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

SceneFeatures extract_features(const DepthImage& depth, const CameraIntrinsics& intrinsics,
                               const RecognitionParams& params) {
  detail::validate_depth_for_features(depth, intrinsics);
  require_input(std::isfinite(params.normal_radius_px) && params.normal_radius_px >= 1.0 && params.normal_radius_px <= 64.0,
                "recognition.normal_radius_px must be in [1, 64], got " + std::to_string(params.normal_radius_px));
  require_input(params.plane_angle_tol > 0.0 && params.plane_angle_tol < 1.5,
                "recognition.plane_angle_tol must be in (0, 1.5) rad, got " + std::to_string(params.plane_angle_tol));
  require_input(params.plane_distance_tol > 0.0,
                "recognition.plane_distance_tol must be > 0 m, got " + std::to_string(params.plane_distance_tol));
  require_input(params.min_region_pixels >= 3,
                "recognition.min_region_pixels must be >= 3, got " + std::to_string(params.min_region_pixels));

  SceneFeatures out;
  out.width = depth.width;
  out.height = depth.height;
  const int half_window = static_cast<int>(std::lround(params.normal_radius_px));

  const auto t0 = std::chrono::steady_clock::now();
  // Reused between frames of one thread: the full-image buffers would otherwise cost page faults
  // comparable to the work itself. Contents never carry over (every element is rewritten).
  static thread_local detail::Cloud cloud;
  detail::back_project(depth, intrinsics, cloud);
  detail::compute_normals(cloud, intrinsics, half_window);
  out.normals_ms = ms_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  out.planes = detail::extract_planes(cloud, intrinsics, params, half_window, out.region);
  out.cylinders = detail::extract_cylinders(cloud, intrinsics, params, out.planes, out.region);
  out.regions_ms = ms_since(t1);
  return out;
}

}  // namespace binpick::recognition
