// Per-pixel normals of an organized cloud. A plain central-difference cross product is too noisy
// for a light-section sensor (σ 0.5 mm over a 6 mm baseline ≈ 7°), so the two tangent vectors are
// box-averaged first (the "average 3-D gradient" idea): ~1° at σ = 0.5 mm with half_window 3.
#include "features_detail.hpp"

#include "binpick/core/error.hpp"

#include <array>
#include <limits>
#include <string>

namespace binpick::recognition {
namespace detail {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Tangent sums of one pixel: du (3), dv (3), and how many valid du / dv were summed.
using Channels = std::array<float, 8>;

// Tangent of pixel i along a pixel offset `step` (±1 or ±width in index space), `reach` pixels each
// way; one-sided next to a jump or a hole so normals reach up to an object's silhouette.
inline bool tangent(const Cloud& c, int i, int step, bool has_minus, bool has_plus, float tol,
                    Eigen::Vector3f& t) {
  const Eigen::Vector3f& p = c.points[i];
  const bool ok_plus = has_plus && c.valid(i + step) && std::abs(c.points[i + step].z() - p.z()) < tol;
  const bool ok_minus = has_minus && c.valid(i - step) && std::abs(p.z() - c.points[i - step].z()) < tol;
  if (ok_plus && ok_minus) {
    t = c.points[i + step] - c.points[i - step];
  } else if (ok_plus) {
    t = 2.0f * (c.points[i + step] - p);
  } else if (ok_minus) {
    t = 2.0f * (p - c.points[i - step]);
  } else {
    return false;
  }
  return true;
}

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
  // so the working set stays in cache (no full-image temporaries).
  const int ring_rows = 2 * h + 2;
  std::vector<Channels> line(static_cast<std::size_t>(W));
  std::vector<Channels> ring(static_cast<std::size_t>(ring_rows) * W);
  std::vector<Channels> acc(static_cast<std::size_t>(W), Channels{});
  const auto horizontal_row = [&](int v) {
    for (int u = 0; u < W; ++u) {
      const int i = v * W + u;
      Channels& ch = line[u];
      ch.fill(0.0f);
      if (!cloud.valid(i)) continue;
      const float tol = jump_tolerance(cloud.points[i].z(), ifx, h);
      Eigen::Vector3f t;
      if (tangent(cloud, i, h, u - h >= 0, u + h < W, tol, t)) {
        ch[0] = t.x(); ch[1] = t.y(); ch[2] = t.z(); ch[6] = 1.0f;
      }
      if (tangent(cloud, i, h * W, v - h >= 0, v + h < H, tol, t)) {
        ch[3] = t.x(); ch[4] = t.y(); ch[5] = t.z(); ch[7] = 1.0f;
      }
    }
    Channels* out = &ring[static_cast<std::size_t>(v % ring_rows) * W];
    Channels s{};
    for (int u = 0; u <= std::min(h, W - 1); ++u)
      for (int k = 0; k < 8; ++k) s[k] += line[u][k];
    for (int u = 0; u < W; ++u) {
      out[u] = s;
      if (u + h + 1 < W)
        for (int k = 0; k < 8; ++k) s[k] += line[u + h + 1][k];
      if (u - h >= 0)
        for (int k = 0; k < 8; ++k) s[k] -= line[u - h][k];
    }
  };
  const auto add_row = [&](int v, float sign) {
    const Channels* row = &ring[static_cast<std::size_t>(v % ring_rows) * W];
    for (int u = 0; u < W; ++u)
      for (int k = 0; k < 8; ++k) acc[u][k] += sign * row[u][k];
  };
  for (int v = 0; v <= std::min(h, H - 1); ++v) {
    horizontal_row(v);
    add_row(v, 1.0f);
  }
  const float min_count = static_cast<float>((h + 1) * (h + 1));  // a quarter window or more
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const int i = v * W + u;
      const Channels& s = acc[u];
      cloud.normals[i] = Eigen::Vector3f(kNaN, kNaN, kNaN);
      if (!cloud.valid(i) || s[6] < min_count || s[7] < min_count) continue;
      const Eigen::Vector3f du(s[0], s[1], s[2]), dv(s[3], s[4], s[5]);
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
  return std::move(cloud.normals);
}

}  // namespace binpick::recognition
