// Surface samples of a model and their agreement with a depth image under a pose.
#include "binpick/recognition/verify.hpp"

#include "binpick/core/error.hpp"

#include <cmath>
#include <string>

namespace binpick::recognition {

namespace {

TriangleMesh box_mesh(const OrientedBox& box) {
  TriangleMesh m;
  const Eigen::Vector3d h = box.half_extents;
  for (int c = 0; c < 8; ++c)
    m.vertices.push_back(box.X_AB * Eigen::Vector3d((c & 1 ? 1 : -1) * h.x(), (c & 2 ? 1 : -1) * h.y(), (c & 4 ? 1 : -1) * h.z()));
  // Outward quads as two triangles each (vertex bit 0 = x, bit 1 = y, bit 2 = z).
  const int q[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

// A sample projected next to a depth edge may round onto the far side of it; only when the whole
// 3x3 neighbourhood lies beyond the sample does the image really see through the surface.
bool farther_around(const DepthImage& depth, int u, int v, double z_limit) {
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= depth.width || vv >= depth.height) continue;
      const float z = depth.at(uu, vv);
      if (std::isfinite(z) && static_cast<double>(z) <= z_limit) return false;
    }
  return true;
}

}  // namespace

SurfaceSamples sample_surface(const ObjectModel& model, double spacing) {
  require_input(std::isfinite(spacing) && spacing > 0.0, "surface sample spacing: expected > 0 m, got " + std::to_string(spacing));
  const TriangleMesh mesh = model.mesh.empty() ? box_mesh(model.boundary_box) : model.mesh;
  SurfaceSamples s;
  s.spacing = spacing;
  const double per_area = 1.0 / (spacing * spacing);
  double carry = 0.0;  // error diffusion: small triangles still add up to their share
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area < 1e-14) continue;
    const Eigen::Vector3d n = cr.normalized();
    carry += area * per_area;
    const int k = static_cast<int>(std::floor(carry));
    carry -= k;
    // R2 low-discrepancy points in the unit square, folded into the triangle.
    constexpr double kA1 = 0.7548776662466927, kA2 = 0.5698402909980532;
    for (int i = 0; i < k; ++i) {
      double u = std::fmod(0.5 + kA1 * (i + 1), 1.0), v = std::fmod(0.5 + kA2 * (i + 1), 1.0);
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      s.p_O.push_back(a + u * (b - a) + v * (c - a));
      s.n_O.push_back(n);
    }
  }
  return s;
}

DepthSupport depth_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                           const CameraIntrinsics& K, double inlier_tol, double through_margin, bool keep_pixels) {
  DepthSupport d;
  const Eigen::Matrix3d R = X_CO.linear();
  const Eigen::Vector3d t = X_CO.translation();
  for (std::size_t i = 0; i < samples.p_O.size(); ++i) {
    const Eigen::Vector3d p = R * samples.p_O[i] + t;
    if (p.z() <= 1e-3 || (R * samples.n_O[i]).dot(p) >= 0.0) continue;  // behind, or facing away
    const double uf = K.fx * p.x() / p.z() + K.cx, vf = K.fy * p.y() / p.z() + K.cy;
    const int u = static_cast<int>(std::lround(uf)), v = static_cast<int>(std::lround(vf));
    if (u < 0 || v < 0 || u >= depth.width || v >= depth.height) continue;
    ++d.facing;
    const float z = depth.at(u, v);
    if (!std::isfinite(z)) continue;
    ++d.measured;
    const double dz = static_cast<double>(z) - p.z();
    if (std::abs(dz) <= inlier_tol) {
      ++d.inliers;
      if (keep_pixels) d.inlier_pixels.push_back(v * depth.width + u);
    } else if (dz > through_margin && farther_around(depth, u, v, p.z() + through_margin)) {
      ++d.through;
    }
  }
  return d;
}

}  // namespace binpick::recognition
