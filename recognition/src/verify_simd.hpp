// The vector builds of depth_support() (verify_avx2.cpp, verify_avx512.cpp), chosen at run time by
// simd_level(): the same counts and inlier pixels as the portable SSE2 path, bit for bit.
#pragma once

#include "binpick/core/depth_image.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace binpick::recognition::detail {

/// The six sample columns (x, y, z, nx, ny, nz) laid out `stride` apart from `x`.
struct ColumnPointers {
  const double *X, *Y, *Z, *NX, *NY, *NZ;
};
inline ColumnPointers column_pointers(const double* x, std::size_t stride) {
  return {x, x + stride, x + 2 * stride, x + 3 * stride, x + 4 * stride, x + 5 * stride};
}

/// What a vector build reads: the sample columns (SurfaceSamples::columns), the runs of samples
/// to test ([ranges[2k], ranges[2k + 1]), in order: the groups not skipped, consecutive ones
/// merged), the pose, the intrinsics and the image.
struct SupportKernelArgs {
  const double* x = nullptr;  ///< then y, z, nx, ny, nz at multiples of stride
  std::size_t stride = 0;
  const std::uint32_t* ranges = nullptr;
  std::size_t range_count = 0;
  double R[9] = {};  ///< row major
  double t[3] = {};
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  const DepthImage* depth = nullptr;
  double inlier_tol = 0.0, through_margin = 0.0;
  /// Where the inliers' pixels go, in sample order, when asked (else nullptr); a build may write
  /// up to 16 entries past the last inlier.
  std::int32_t* pixels = nullptr;
  /// Scratch of tested + 16 entries each: the pixels and depths of the samples kept, then of those
  /// that may see through (checked after the pass, farther_around(), so that no branch on a
  /// gathered depth stalls it).
  std::int32_t* kept_pixels = nullptr;
  double* kept_z = nullptr;
};

struct SupportCounts {
  int facing = 0, measured = 0, inliers = 0, through = 0;
};

SupportCounts depth_support_avx2(const SupportKernelArgs& a);
SupportCounts depth_support_avx512(const SupportKernelArgs& a);

/// samples_for_search()'s test of every sample (search_samples.cpp), on the columns: bit i % 8 of
/// keep[i / 8] tells whether sample i is kept. The same doubles as the portable loop there, where
/// Eigen evaluates X_CO * p_O for all three rows column by column and R * n_O as depth_support's.
struct SearchKeepArgs {
  const double* x = nullptr;  ///< then y, z, nx, ny, nz at multiples of stride
  std::size_t stride = 0, count = 0;
  double R[9] = {};  ///< row major
  double t[3] = {}, centre[3] = {};
  double max_turn = 0.0, max_shift = 0.0;
  std::uint8_t* keep = nullptr;  ///< (count + 7) / 8 bytes
};
void search_keep_avx2(const SearchKeepArgs& a);
void search_keep_avx512(const SearchKeepArgs& a);

/// A sample projected next to a depth edge may round onto the far side of it; only when the whole
/// 3x3 neighbourhood lies beyond the sample does the image really see through the surface.
inline bool farther_around(const DepthImage& depth, int u, int v, double z_limit) {
  if (u > 0 && v > 0 && u + 1 < depth.width && v + 1 < depth.height) {  // inside: no bounds to test
    const float* row = depth.depth.data() + static_cast<std::size_t>(v - 1) * depth.width + (u - 1);
    for (int dv = 0; dv < 3; ++dv, row += depth.width)
      for (int du = 0; du < 3; ++du)
        if (std::isfinite(row[du]) && static_cast<double>(row[du]) <= z_limit) return false;
    return true;
  }
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= depth.width || vv >= depth.height) continue;
      const float z = depth.at(uu, vv);
      if (std::isfinite(z) && static_cast<double>(z) <= z_limit) return false;
    }
  return true;
}

}  // namespace binpick::recognition::detail
