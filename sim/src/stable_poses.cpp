#include "binpick/sim/stable_poses.hpp"

#include "binpick/core/geometry.hpp"
#include "binpick/sim/convex_hull.hpp"

#include <Eigen/Geometry>

#include <algorithm>

namespace binpick::sim {

namespace {

struct FaceGroup {
  Eigen::Vector3d normal;
  double offset;
  double area = 0.0;
  std::vector<Eigen::Vector3d> points;
};

/// Signed distance of q from the boundary of the convex polygon (positive inside), in 2-D.
double inside_margin(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  // poly: convex hull, counter-clockwise.
  double margin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i];
    const Eigen::Vector2d b = poly[(i + 1) % poly.size()];
    const Eigen::Vector2d e = (b - a).normalized();
    const double d = e.x() * (q.y() - a.y()) - e.y() * (q.x() - a.x());
    margin = std::min(margin, d);
  }
  return margin;
}

}  // namespace

std::vector<RestingPose> stable_resting_poses(const std::vector<Eigen::Vector3d>& points_O, const Eigen::Vector3d& com_O,
                                              double min_margin) {
  const TriangleMesh hull = convex_hull(points_O);
  std::vector<FaceGroup> groups;
  // Coplanar triangles are one support polygon: group by (normal, offset).
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const Eigen::Vector3d n = hull.face_normal(t);
    if (n.squaredNorm() == 0.0) continue;
    const Eigen::Vector3d& a = hull.vertices[static_cast<std::size_t>(hull.triangles[t].x())];
    const double offset = n.dot(a);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const FaceGroup& g) {
      return g.normal.dot(n) > 1.0 - 1e-6 && std::abs(g.offset - offset) < 1e-6;
    });
    if (it == groups.end()) {
      groups.push_back(FaceGroup{n, offset, 0.0, {}});
      it = std::prev(groups.end());
    }
    it->area += hull.face_area(t);
    for (int k = 0; k < 3; ++k) it->points.push_back(hull.vertices[static_cast<std::size_t>(hull.triangles[t][k])]);
  }
  std::vector<RestingPose> poses;
  for (const FaceGroup& g : groups) {
    // Rotation taking the face normal to -z_W.
    const Eigen::Matrix3d R_WO = Eigen::Quaterniond::FromTwoVectors(g.normal, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d u = R_WO.transpose() * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d v = R_WO.transpose() * Eigen::Vector3d::UnitY();
    std::vector<Eigen::Vector2d> poly;
    for (const auto& p : g.points) poly.emplace_back(u.dot(p), v.dot(p));
    poly = convex_hull_2d(poly);
    if (poly.size() < 3) continue;
    const double margin = inside_margin(poly, {u.dot(com_O), v.dot(com_O)});
    if (margin < min_margin) continue;
    // The face plane n·p = offset becomes the floor z = 0: origin height = offset.
    poses.push_back({R_WO, g.offset, g.area * margin});
  }
  std::stable_sort(poses.begin(), poses.end(), [](const auto& a, const auto& b) { return a.weight > b.weight; });
  return poses;
}

}  // namespace binpick::sim
