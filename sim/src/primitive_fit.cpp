#include "binpick/sim/primitive_fit.hpp"

#include "binpick/sim/convex_hull.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace binpick::sim {

namespace {

/// Distinct unit normals of the hull's faces (up to sign).
std::vector<Eigen::Vector3d> face_directions(const TriangleMesh& hull) {
  std::vector<Eigen::Vector3d> dirs;
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const Eigen::Vector3d n = hull.face_normal(t);
    if (n.squaredNorm() < 0.5) continue;
    const bool known =
        std::any_of(dirs.begin(), dirs.end(), [&](const Eigen::Vector3d& d) { return std::abs(d.dot(n)) > 1.0 - 1e-9; });
    if (!known) dirs.push_back(n);
  }
  return dirs;
}

/// Orthonormal right-handed frame with x = a.
Eigen::Matrix3d frame_with_x(const Eigen::Vector3d& a) {
  const Eigen::Vector3d helper = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d y = a.cross(helper).normalized();
  Eigen::Matrix3d R;
  R.col(0) = a;
  R.col(1) = y;
  R.col(2) = a.cross(y);
  return R;
}

/// The box with axes R around the hull; accepted when every corner is within tol of a hull vertex
/// (the hull lies inside the box, so the two then differ by at most tol).
bool try_box(const std::vector<Eigen::Vector3d>& verts, const Eigen::Matrix3d& R, double tol, PrimitiveFit& out) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& p : verts) {
    const Eigen::Vector3d q = R.transpose() * p;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d half = 0.5 * (hi - lo);
  if ((half.array() <= tol).any()) return false;
  const Eigen::Vector3d mid = 0.5 * (hi + lo);
  double worst = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner =
        R * (mid + Eigen::Vector3d(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(), c & 4 ? half.z() : -half.z()));
    double nearest = 1e300;
    for (const auto& p : verts) nearest = std::min(nearest, (p - corner).norm());
    worst = std::max(worst, nearest);
    if (worst > tol) return false;
  }
  out.kind = PrimitiveFit::kBox;
  out.X_AP = Pose::Identity();
  out.X_AP.linear() = R;
  out.X_AP.translation() = R * mid;
  out.half_extents = half;
  out.deviation = worst;
  return true;
}

/// The cylinder along axis a: every vertex on one of the two end planes, and each end polygon (its
/// vertices and the midpoints of its sides) within tol of the circle of the volume-preserving radius.
/// The hull is the convex hull of its two end polygons and the cylinder that of its two circles, so
/// they then differ by at most tol.
bool try_cylinder(const std::vector<Eigen::Vector3d>& verts, double volume, const Eigen::Vector3d& a, double tol,
                  PrimitiveFit& out) {
  const Eigen::Matrix3d R = frame_with_x(a);
  std::vector<Eigen::Vector3d> local;
  double t0 = 1e300, t1 = -1e300;
  for (const auto& p : verts) {
    local.push_back(R.transpose() * p);
    t0 = std::min(t0, local.back().x());
    t1 = std::max(t1, local.back().x());
  }
  const double h = t1 - t0;
  if (h <= 2.0 * tol) return false;
  std::vector<Eigen::Vector2d> caps[2];
  for (const auto& q : local) {
    if (std::abs(q.x() - t0) <= tol)
      caps[0].emplace_back(q.y(), q.z());
    else if (std::abs(q.x() - t1) <= tol)
      caps[1].emplace_back(q.y(), q.z());
    else
      return false;  // a vertex between the ends: not a cylinder
  }
  if (caps[0].size() < 6 || caps[1].size() < 6) return false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& cap : caps) {
    for (const auto& q : cap) centre += q;
  }
  centre /= static_cast<double>(caps[0].size() + caps[1].size());
  const double radius = std::sqrt(volume / (M_PI * h));
  double worst = 0.0;
  for (auto& cap : caps) {
    // Sorted by angle about the axis = the order of the (convex) end polygon's boundary.
    std::sort(cap.begin(), cap.end(), [&](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
      return std::atan2(u.y() - centre.y(), u.x() - centre.x()) < std::atan2(v.y() - centre.y(), v.x() - centre.x());
    });
    for (std::size_t i = 0; i < cap.size(); ++i) {
      const Eigen::Vector2d& u = cap[i];
      const Eigen::Vector2d& v = cap[(i + 1) % cap.size()];
      worst = std::max({worst, std::abs((u - centre).norm() - radius), std::abs((0.5 * (u + v) - centre).norm() - radius)});
      if (worst > tol) return false;
    }
  }
  out.kind = PrimitiveFit::kCylinder;
  out.X_AP = Pose::Identity();
  out.X_AP.linear() = R;
  out.X_AP.translation() = R * Eigen::Vector3d(0.5 * (t0 + t1), centre.x(), centre.y());
  out.half_extents = Eigen::Vector3d(0.5 * h, radius, radius);
  out.deviation = worst;
  return true;
}

}  // namespace

PrimitiveFit fit_primitive(const std::vector<Eigen::Vector3d>& points, double tolerance) {
  PrimitiveFit out;
  const TriangleMesh hull = convex_hull(points);
  if (hull.empty() || !(tolerance > 0.0)) return out;
  const std::vector<Eigen::Vector3d>& verts = hull.vertices;
  const std::vector<Eigen::Vector3d> dirs = face_directions(hull);
  // Box: its faces come in three perpendicular directions, so it has at most 3 distinct ones
  // (more would be cut corners or a prism).
  if (dirs.size() == 3 && verts.size() == 8) {
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      for (std::size_t j = i + 1; j < dirs.size(); ++j) {
        if (std::abs(dirs[i].dot(dirs[j])) > 1e-6) continue;
        Eigen::Matrix3d R;
        R.col(0) = dirs[i];
        R.col(1) = (dirs[j] - dirs[j].dot(dirs[i]) * dirs[i]).normalized();
        R.col(2) = R.col(0).cross(R.col(1));
        if (try_box(verts, R, tolerance, out)) return out;
      }
    }
    return out;
  }
  // Cylinder: the axis is a principal axis of inertia (any symmetric solid's is) and the normal
  // of the two end faces; try both sources.
  const MassProperties mp = mass_properties(hull);
  if (!(mp.volume > 0.0)) return out;
  std::vector<Eigen::Vector3d> axes;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mp.inertia_per_density);
  for (int k = 0; k < 3; ++k) axes.push_back(eig.eigenvectors().col(k).normalized());
  for (const auto& d : dirs) axes.push_back(d);
  for (const auto& a : axes) {
    if (try_cylinder(verts, mp.volume, a, tolerance, out)) return out;
  }
  return PrimitiveFit{};
}

}  // namespace binpick::sim
