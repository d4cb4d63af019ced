// Analytic ray casting of rectangles, boxes, cylinders and infinite planes into a DepthImage, so
// feature tests (and bench_features) know the exact answer. Camera frame C, OpenCV convention.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/rng.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <vector>

namespace binpick::test {

/// A rectangle: centre, unit in-plane axes u and v, half sizes.
struct RectPatch {
  Eigen::Vector3d center, u, v;
  double half_u, half_v;
};
/// An oriented box: R_CB columns are the box axes in C.
struct Box {
  Eigen::Matrix3d R_CB;
  Eigen::Vector3d center;
  Eigen::Vector3d half;
};
/// A closed cylinder (with caps): axis through center, unit axis, radius, half length.
struct Cylinder {
  Eigen::Vector3d center, axis;
  double radius, half_length;
};
/// n·p = d.
struct InfinitePlane {
  Eigen::Vector3d n;
  double d;
};

struct RaycastScene {
  std::vector<RectPatch> rects;
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<InfinitePlane> planes;
};

inline double hit_rect(const RectPatch& r, const Eigen::Vector3d& ray) {
  const Eigen::Vector3d n = r.u.cross(r.v);
  const double nr = n.dot(ray);
  if (std::abs(nr) < 1e-12) return -1.0;
  const double t = n.dot(r.center) / nr;
  const Eigen::Vector3d q = t * ray - r.center;
  return (std::abs(q.dot(r.u)) <= r.half_u && std::abs(q.dot(r.v)) <= r.half_v) ? t : -1.0;
}

inline double hit_box(const Box& b, const Eigen::Vector3d& ray) {
  const Eigen::Vector3d o = b.R_CB.transpose() * (-b.center);
  const Eigen::Vector3d d = b.R_CB.transpose() * ray;
  double t0 = -1e30, t1 = 1e30;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d(k)) < 1e-15) {
      if (std::abs(o(k)) > b.half(k)) return -1.0;
      continue;
    }
    double ta = (-b.half(k) - o(k)) / d(k), tb = (b.half(k) - o(k)) / d(k);
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return (t0 <= t1 && t0 > 0.0) ? t0 : -1.0;
}

inline double hit_cylinder(const Cylinder& c, const Eigen::Vector3d& ray) {
  double best = -1.0;
  const auto take = [&best](double t) {
    if (t > 0.0 && (best < 0.0 || t < best)) best = t;
  };
  const Eigen::Vector3d o = -c.center;
  const Eigen::Vector3d w = o - o.dot(c.axis) * c.axis;
  const Eigen::Vector3d dp = ray - ray.dot(c.axis) * c.axis;
  const double A = dp.squaredNorm(), B = 2.0 * w.dot(dp), C = w.squaredNorm() - c.radius * c.radius;
  const double disc = B * B - 4.0 * A * C;
  if (A > 1e-15 && disc >= 0.0) {
    for (const double t : {(-B - std::sqrt(disc)) / (2.0 * A), (-B + std::sqrt(disc)) / (2.0 * A)}) {
      if (std::abs((o + t * ray).dot(c.axis)) <= c.half_length) take(t);
    }
  }
  for (const double s : {-1.0, 1.0}) {
    const Eigen::Vector3d cap = c.center + s * c.half_length * c.axis;
    const double nr = c.axis.dot(ray);
    if (std::abs(nr) < 1e-15) continue;
    const double t = c.axis.dot(cap) / nr;
    const Eigen::Vector3d q = t * ray - cap;
    if (q.squaredNorm() <= c.radius * c.radius) take(t);
  }
  return best;
}

/// Renders z-depth (NaN where nothing is hit); optional Gaussian z noise of sigma (m).
inline DepthImage render(const RaycastScene& s, const CameraIntrinsics& K, double sigma = 0.0, Rng* rng = nullptr) {
  DepthImage img(K.width, K.height);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      double best = std::numeric_limits<double>::infinity();
      const auto take = [&best](double t) {
        if (t > 0.0 && t < best) best = t;
      };
      for (const auto& r : s.rects) take(hit_rect(r, ray));
      for (const auto& b : s.boxes) take(hit_box(b, ray));
      for (const auto& c : s.cylinders) take(hit_cylinder(c, ray));
      for (const auto& p : s.planes) {
        const double nr = p.n.dot(ray);
        if (std::abs(nr) > 1e-12) take(p.d / nr);
      }
      if (std::isfinite(best)) {
        double z = best;  // ray.z() == 1, so the ray parameter is the z-depth
        if (sigma > 0.0 && rng != nullptr) z += sigma * standard_normal(*rng);
        img.at(u, v) = static_cast<float>(z);
      }
    }
  }
  return img;
}

/// Rotation about a unit axis.
inline Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace binpick::test
