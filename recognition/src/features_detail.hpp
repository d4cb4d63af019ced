// Internals of feature extraction shared by normals.cpp, plane_regions.cpp, plane_rectangle.cpp and
// cylinder_regions.cpp: the organized cloud, region moments and the depth-jump rule.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/features.hpp"
#include "huge_page_allocator.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

namespace binpick::recognition::detail {

/// Label values of pixels that belong to no plane: -1 = free, -2 = rejected as curved (kept for
/// the cylinder stage, never given to a plane).
inline constexpr int kFree = -1;
inline constexpr int kCurved = -2;

/// Pixel index -> (u, v) without a hardware division per pixel in the region-growing loops:
/// v = ⌊i·m / 2⁴⁰⌋ with m = ⌈2⁴⁰/W⌉ is exact for i < 2²⁴ and W < 2¹⁶ (error < i/2⁴⁰ < 1/W).
struct PixelIndexer {
  int width = 1;
  std::uint64_t magic = 0;
  bool fast = false;
  PixelIndexer(int w, int h)
      : width(w),
        magic(((std::uint64_t{1} << 40) + static_cast<std::uint64_t>(w) - 1) / static_cast<std::uint64_t>(w)),
        fast(static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) < (std::uint64_t{1} << 24) && w < 65536) {}
  [[nodiscard]] int row(int i) const {
    return fast ? static_cast<int>((static_cast<std::uint64_t>(i) * magic) >> 40) : i / width;
  }
};

/// A full-image buffer on huge pages where the system offers them (see huge_page_allocator.hpp).
template <class T>
using ImageBuffer = std::vector<T, HugePageAllocator<T>>;

/// Back-projected points (NaN where the depth is missing or not positive) and normals.
struct Cloud {
  int width = 0;
  int height = 0;
  ImageBuffer<Eigen::Vector3f> points;
  ImageBuffer<Eigen::Vector3f> normals;
  [[nodiscard]] bool valid(int i) const { return std::isfinite(points[i].z()); }
  [[nodiscard]] bool has_normal(int i) const { return std::isfinite(normals[i].z()); }
};

/// Largest |Δz| between two pixels `steps` apart that still counts as one surface: a surface
/// inclined up to ~76° to the view ray plus a fixed allowance for range noise.
inline float jump_tolerance(float z, float inv_fx, int steps) { return static_cast<float>(steps) * z * inv_fx * 4.0f + 0.003f; }

/// First and second moments of a point set, enough to refit a plane and to merge regions.
struct Moments {
  double n = 0.0;
  double sx = 0, sy = 0, sz = 0;
  double sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;

  void add(const Eigen::Vector3f& p) {
    const double x = p.x(), y = p.y(), z = p.z();
    n += 1.0;
    sx += x;
    sy += y;
    sz += z;
    sxx += x * x;
    sxy += x * y;
    sxz += x * z;
    syy += y * y;
    syz += y * z;
    szz += z * z;
  }
  void merge(const Moments& o) {
    n += o.n;
    sx += o.sx;
    sy += o.sy;
    sz += o.sz;
    sxx += o.sxx;
    sxy += o.sxy;
    sxz += o.sxz;
    syy += o.syy;
    syz += o.syz;
    szz += o.szz;
  }
  [[nodiscard]] Eigen::Vector3d centroid() const { return Eigen::Vector3d(sx, sy, sz) / n; }
  [[nodiscard]] Eigen::Matrix3d covariance() const;
};

/// Least-squares plane of the moments: unit normal towards the camera (n·c < 0), offset (n·p = d),
/// centroid and mean squared distance. False when there are fewer than 3 points or no unique plane.
/// closed_form: Eigen's direct 3×3 solver (fast, slightly less accurate; for seeds).
bool fit_plane(const Moments& m, Eigen::Vector3d& normal, double& offset, Eigen::Vector3d& centroid, double& mse,
               bool closed_form = false);

/// Normals of the organized cloud (fills cloud.normals): central differences over `half_window`
/// pixels, one-sided next to depth jumps, averaged over a (2·half_window+1)² box.
void compute_normals(Cloud& cloud, const CameraIntrinsics& intrinsics, int half_window);

/// The 2×2-binned cloud of `full` (whose points are set; its normals are not needed): a cell's
/// point is the mean of its valid pixels on the nearest surface (within one pixel's depth jump of
/// the nearest), so a cell across a silhouette takes the front object, never a point in the gap;
/// its normal is the mean of those pixels' full-resolution normals (compute_normals()), kept only
/// when they agree (not across a crease). The full-resolution normals are consumed two rows at a
/// time and never stored.
void compute_binned_normals(const Cloud& full, const CameraIntrinsics& intrinsics, int half_window, Cloud& binned);

/// Throws InputError unless the image has the intrinsics' size and width·height values.
void validate_depth_for_features(const DepthImage& depth, const CameraIntrinsics& intrinsics);

/// Back-projects a validated depth image into cloud.points.
void back_project(const DepthImage& depth, const CameraIntrinsics& intrinsics, Cloud& cloud);

/// Region growing of planes over the free pixels; writes plane indices into `label` (others stay
/// kFree or kCurved) and returns the fitted planes (rectangles included). Seeds are fitted on
/// block×block cells (8 at full resolution, 4 on the 2×2-binned cloud: the same 8 image pixels).
std::vector<ScenePlane> extract_planes(const Cloud& cloud, const CameraIntrinsics& intrinsics, const RecognitionParams& params,
                                       int normal_half_window, std::vector<int>& label, int block = 8);

/// Area, pixel count and covering rectangle of each plane from the pixels labelled with its index
/// (labels outside 0..planes.size()-1 are ignored) of an image with the intrinsics K.
void measure_planes(std::vector<ScenePlane>& planes, const std::vector<int>& label, const CameraIntrinsics& K);

/// Cylinders from the pixels that no plane took and from thin planes (strips the plane angle
/// tolerance cut out of a curved surface; those planes are removed). Rewrites `label` to the final
/// numbering: plane index, planes.size() + cylinder index, or -1.
std::vector<SceneCylinder> extract_cylinders(const Cloud& cloud, const CameraIntrinsics& intrinsics,
                                             const RecognitionParams& params, std::vector<ScenePlane>& planes,
                                             std::vector<int>& label);

/// Min-area rectangle covering 2-D points (rotating calipers over the convex hull). Returns the
/// centre, the unit direction of the longer side and the two half extents (half_u ≥ half_v).
struct Rect2 {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d axis_u = Eigen::Vector2d::UnitX();
  double half_u = 0.0;
  double half_v = 0.0;
};
Rect2 min_area_rectangle(std::vector<Eigen::Vector2d>& points);

}  // namespace binpick::recognition::detail
