// extract_features(): input checks, then normals -> planes -> cylinders, each stage timed. A full-size
// image is segmented on a 2×2-binned cloud (a quarter of the per-pixel work in every stage; the
// binning also halves the range noise) and the labels are mapped back to the full image.
#include "features_detail.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/timing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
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

// Images at least this size are binned 2×2; smaller ones (unit tests' tiny inputs, thumbnails) keep
// every pixel, where a face would otherwise shrink to a handful of cells.
constexpr int kMinBinnedWidth = 128, kMinBinnedHeight = 96;

// Intrinsics of the 2×2-binned image: cell (u', v') covers pixels 2u'..2u'+1, centred at 2u'+0.5.
CameraIntrinsics binned_intrinsics(const CameraIntrinsics& K) {
  CameraIntrinsics B = K;
  B.width = K.width / 2;
  B.height = K.height / 2;
  B.fx = 0.5 * K.fx;
  B.fy = 0.5 * K.fy;
  B.cx = 0.5 * (K.cx - 0.5);
  B.cy = 0.5 * (K.cy - 0.5);
  return B;
}

}  // namespace

namespace {

void keep(const detail::Cloud& cloud, int step, SceneFeatures& out) {
  out.cloud_width = cloud.width;
  out.cloud_height = cloud.height;
  out.cloud_step = step;
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  out.cloud_points.assign(cloud.points.data(), cloud.points.data() + n);
  out.cloud_normals.assign(cloud.normals.data(), cloud.normals.data() + n);
}

}  // namespace

SceneFeatures extract_features(const DepthImage& depth, const CameraIntrinsics& intrinsics, const RecognitionParams& params,
                               bool keep_cloud) {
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
  static thread_local detail::Cloud cloud, binned;
  detail::back_project(depth, intrinsics, cloud);
  const bool bin = depth.width >= kMinBinnedWidth && depth.height >= kMinBinnedHeight;
  if (!bin) {
    detail::compute_normals(cloud, intrinsics, half_window);
    out.normals_ms = ms_since(t0);
    const auto t1 = std::chrono::steady_clock::now();
    out.planes = detail::extract_planes(cloud, intrinsics, params, half_window, out.region);
    out.cylinders = detail::extract_cylinders(cloud, intrinsics, params, out.planes, out.region);
    out.regions_ms = ms_since(t1);
    if (keep_cloud) keep(cloud, 1, out);
    return out;
  }

  // The binned pipeline: windows and pixel counts scaled to the cell size, metric tolerances kept.
  const CameraIntrinsics BK = binned_intrinsics(intrinsics);
  detail::compute_binned_normals(cloud, intrinsics, half_window, binned);
  const int binned_window = std::max(1, half_window / 2);
  out.normals_ms = ms_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  RecognitionParams bp = params;
  bp.min_region_pixels = std::max(3, params.min_region_pixels / 4);
  static thread_local std::vector<int> cells;
  out.planes = detail::extract_planes(binned, BK, bp, binned_window, cells, 4);
  out.cylinders = detail::extract_cylinders(binned, BK, bp, out.planes, cells);
  // Back to full pixels: a valid pixel takes its cell's label when it lies on that cell's surface
  // (a cell on a silhouette or a crease also holds pixels of the other side), and the plane
  // measures that depend on the pixel grid (area, covering rectangle, RMS) are taken there.
  const int W = depth.width, H = depth.height, BW = BK.width, BH = BK.height;
  const int P = static_cast<int>(out.planes.size());
  const int C = static_cast<int>(out.cylinders.size());
  const float tol = static_cast<float>(params.plane_distance_tol);
  std::vector<Eigen::Vector3f> pn(static_cast<std::size_t>(P)), cc(static_cast<std::size_t>(C)), ca(static_cast<std::size_t>(C));
  std::vector<float> pd(static_cast<std::size_t>(P)), cr(static_cast<std::size_t>(C));
  for (int p = 0; p < P; ++p) {
    pn[p] = out.planes[p].normal_C.cast<float>();
    pd[p] = static_cast<float>(out.planes[p].offset);
  }
  for (int c = 0; c < C; ++c) {
    cc[c] = out.cylinders[c].center_C.cast<float>();
    ca[c] = out.cylinders[c].axis_C.cast<float>();
    cr[c] = static_cast<float>(out.cylinders[c].radius);
  }
  std::vector<double> ss(static_cast<std::size_t>(P + C), 0.0);
  std::vector<int> count(static_cast<std::size_t>(P + C), 0);
  out.region.assign(static_cast<std::size_t>(W) * H, -1);
  // Sums of the current run of one id are kept in registers and written back when the id
  // changes: `++count[id]` per pixel made every pixel wait for the previous one's store. The
  // additions happen in the same order, so the sums are the same.
  int run_id = -1, run_count = 0;
  double run_ss = 0.0;
  const auto switch_to = [&](int id) {
    if (run_id >= 0) {
      ss[run_id] = run_ss;
      count[run_id] = run_count;
    }
    run_id = id;
    if (id >= 0) {
      run_ss = ss[id];
      run_count = count[id];
    }
  };
  // The points are recomputed from the depths as back_project() computed them (the same float
  // operations, so the same bits): a third of the memory traffic of reading the cloud again.
  const float ifx = static_cast<float>(1.0 / intrinsics.fx), ify = static_cast<float>(1.0 / intrinsics.fy);
  const float cxf = static_cast<float>(intrinsics.cx), cyf = static_cast<float>(intrinsics.cy);
  static thread_local std::vector<float> ray_x;
  ray_x.resize(static_cast<std::size_t>(2 * BW));
  for (int u = 0; u < 2 * BW; ++u) ray_x[u] = (static_cast<float>(u) - cxf) * ifx;
  for (int v = 0; v < 2 * BH; ++v) {
    const int* crow = cells.data() + static_cast<std::size_t>(v / 2) * BW;
    int* row = out.region.data() + static_cast<std::size_t>(v) * W;
    const float* zrow = depth.depth.data() + static_cast<std::size_t>(v) * W;
    const float yv = (static_cast<float>(v) - cyf) * ify;
    // Cell by cell: a cell without a label skips both its pixels of this row.
    for (int b = 0; b < BW; ++b) {
      const int id = crow[b];
      if (id < 0) continue;
      for (int u = 2 * b; u < 2 * b + 2; ++u) {
        const float z = zrow[u];
        if (!(std::isfinite(z) && z > 0.0f)) continue;  // a hole: back_project() gave NaN
        const Eigen::Vector3f q(ray_x[u] * z, yv * z, z);
        float e;
        if (id < P) {
          e = pn[id].dot(q) - pd[id];
        } else {
          const Eigen::Vector3f w = q - cc[id - P];
          e = (w - w.dot(ca[id - P]) * ca[id - P]).norm() - cr[id - P];
        }
        if (!(std::abs(e) < tol)) continue;
        row[u] = id;
        if (id != run_id) switch_to(id);
        run_ss += static_cast<double>(e) * e;
        ++run_count;
      }
    }
  }
  switch_to(-1);
  for (int p = 0; p < P; ++p)
    if (count[p] > 0) out.planes[p].rms = std::sqrt(ss[p] / count[p]);
  for (int c = 0; c < C; ++c) {
    out.cylinders[c].pixel_count = count[P + c];
    if (count[P + c] > 0) out.cylinders[c].rms = std::sqrt(ss[P + c] / count[P + c]);
  }
  detail::measure_planes(out.planes, out.region, intrinsics);
  out.regions_ms = ms_since(t1);
  if (keep_cloud) keep(binned, 2, out);
  return out;
}

}  // namespace binpick::recognition
