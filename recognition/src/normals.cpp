// Per-pixel normals of an organized cloud. A plain central-difference cross product is too noisy
// for a light-section sensor (σ 0.5 mm over a 6 mm baseline ≈ 7°), so the two tangent vectors are
// box-averaged first (the "average 3-D gradient" idea): ~1° at σ = 0.5 mm with half_window 3.
#include "features_detail.hpp"

#include "binpick/core/error.hpp"

#include <limits>
#include <string>

namespace binpick::recognition {
namespace detail {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

void back_project(const DepthImage& depth, const CameraIntrinsics& K, Cloud& cloud) {
  cloud.width = depth.width;
  cloud.height = depth.height;
  const std::size_t n = depth.depth.size();
  cloud.points.resize(n);
  const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  for (int v = 0; v < depth.height; ++v) {
    const float yv = (static_cast<float>(v) - cy) * ify;
    for (int u = 0; u < depth.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * depth.width + u;
      const float z = depth.depth[i];
      if (std::isfinite(z) && z > 0.0f) {
        cloud.points[i] = Eigen::Vector3f((static_cast<float>(u) - cx) * ifx * z, yv * z, z);
      } else {
        cloud.points[i] = Eigen::Vector3f(kNaN, kNaN, kNaN);
      }
    }
  }
}

void compute_normals(Cloud& cloud, const CameraIntrinsics& K, int h) {
  const int W = cloud.width, H = cloud.height;
  const std::size_t n = static_cast<std::size_t>(W) * H;
  cloud.normals.resize(n);
  if (n == 0) return;
  const float ifx = static_cast<float>(1.0 / K.fx);

  // Separable box filter over per-pixel tangents, streamed row by row: each image row's tangents
  // are summed horizontally into a ring of 2h+2 rows, and `acc` slides over the ring vertically,
  // so the working set stays in cache (no full-image temporaries). A pixel's eight channels (du xyz,
  // dv xyz, du count, dv count) are adjacent.
  constexpr int C = 8;
  const std::size_t Wc = static_cast<std::size_t>(W);
  const int ring_rows = 2 * h + 2;
  static thread_local std::vector<float> line, ring, acc;  // reused between frames (see features.cpp)
  line.assign(C * Wc, 0.0f);
  ring.resize(static_cast<std::size_t>(ring_rows) * C * Wc);
  acc.assign(C * Wc, 0.0f);
  const Eigen::Vector3f* points = cloud.points.data();
  const auto horizontal_row = [&](int v) {
    float* L = line.data();
    const Eigen::Vector3f* row = points + static_cast<std::size_t>(v) * Wc;
    const Eigen::Vector3f* up = v - h >= 0 ? row - static_cast<std::size_t>(h) * Wc : nullptr;
    const Eigen::Vector3f* down = v + h < H ? row + static_cast<std::size_t>(h) * Wc : nullptr;
    for (int u = 0; u < W; ++u) {
      // A tangent over `h` pixels each way, one-sided next to a jump or a hole so normals reach
      // up to an object's silhouette. A missing point has z = NaN, which fails every |Δz| < tol
      // test (tol is NaN too at a missing pixel), so no separate validity test is needed.
      const Eigen::Vector3f& p = row[u];
      const float z = p.z();
      const float tol = jump_tolerance(z, ifx, h);
      // Central difference to the neighbours `plus` and `minus` (null past the border), doubled
      // when only one side is usable; t = 3 tangent floats, valid = the count channel.
      const auto tangent = [&](const Eigen::Vector3f* plus, const Eigen::Vector3f* minus, float* t, float& valid) {
        const bool okp = plus != nullptr && std::abs(plus->z() - z) < tol;
        const bool okm = minus != nullptr && std::abs(z - minus->z()) < tol;
        const Eigen::Vector3f& a = okp ? *plus : p;
        const Eigen::Vector3f& b = okm ? *minus : p;
        const bool any = okp || okm;
        const float sc = okp && okm ? 1.0f : 2.0f;
        t[0] = any ? sc * (a.x() - b.x()) : 0.0f;
        t[1] = any ? sc * (a.y() - b.y()) : 0.0f;
        t[2] = any ? sc * (a.z() - b.z()) : 0.0f;
        valid = any ? 1.0f : 0.0f;
      };
      tangent(u + h < W ? row + u + h : nullptr, u - h >= 0 ? row + u - h : nullptr, &L[u * C + 0], L[u * C + 6]);
      tangent(down != nullptr ? down + u : nullptr, up != nullptr ? up + u : nullptr, &L[u * C + 3], L[u * C + 7]);
    }
    // The eight channels of a pixel are adjacent, so they slide together as two SIMD vectors.
    float* out = ring.data() + static_cast<std::size_t>(v % ring_rows) * C * Wc;
    float s[C] = {};
    for (int u = 0; u <= std::min(h, W - 1); ++u)
      for (int k = 0; k < C; ++k) s[k] += L[u * C + k];
    for (int u = 0; u < W; ++u) {
      for (int k = 0; k < C; ++k) out[u * C + k] = s[k];
      if (u + h + 1 < W)
        for (int k = 0; k < C; ++k) s[k] += L[(u + h + 1) * C + k];
      if (u - h >= 0)
        for (int k = 0; k < C; ++k) s[k] -= L[(u - h) * C + k];
    }
  };
  const auto add_row = [&](int v, float sign) {
    const float* row = ring.data() + static_cast<std::size_t>(v % ring_rows) * C * Wc;
    float* a = acc.data();
    for (std::size_t k = 0; k < C * Wc; ++k) a[k] += sign * row[k];
  };
  for (int v = 0; v <= std::min(h, H - 1); ++v) {
    horizontal_row(v);
    add_row(v, 1.0f);
  }
  const float min_count = static_cast<float>((h + 1) * (h + 1));  // a quarter window or more
  const float* a = acc.data();
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const int i = v * W + u;
      cloud.normals[i] = Eigen::Vector3f(kNaN, kNaN, kNaN);
      if (!cloud.valid(i) || a[u * C + 6] < min_count || a[u * C + 7] < min_count) continue;
      const Eigen::Vector3f du(a[u * C + 0], a[u * C + 1], a[u * C + 2]);
      const Eigen::Vector3f dv(a[u * C + 3], a[u * C + 4], a[u * C + 5]);
      Eigen::Vector3f nrm = du.cross(dv);
      const float len = nrm.norm();
      if (!(len > 1e-12f)) continue;
      nrm /= len;
      if (nrm.dot(cloud.points[i]) > 0.0f) nrm = -nrm;
      cloud.normals[i] = nrm;
    }
    const int add = v + h + 1, sub = v - h;
    if (sub >= 0) add_row(sub, -1.0f);  // before `add` overwrites its ring slot
    if (add < H) {
      horizontal_row(add);
      add_row(add, 1.0f);
    }
  }
}

}  // namespace detail

std::vector<Eigen::Vector3f> estimate_normals(const DepthImage& depth, const CameraIntrinsics& intrinsics,
                                              int half_window) {
  detail::validate_depth_for_features(depth, intrinsics);
  require_input(half_window >= 1 && half_window <= 64,
                "estimate_normals: half_window must be in 1..64, got " + std::to_string(half_window));
  detail::Cloud cloud;
  detail::back_project(depth, intrinsics, cloud);
  detail::compute_normals(cloud, intrinsics, half_window);
  return std::vector<Eigen::Vector3f>(cloud.normals.begin(), cloud.normals.end());
}

}  // namespace binpick::recognition
