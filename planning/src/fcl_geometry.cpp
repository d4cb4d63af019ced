// FCL geometry building and the two discrete queries planning needs; the separating-axis sweep
// gives the exact contact interval of a translating box, which FCL then confirms.
#include "fcl_geometry.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <cmath>

namespace binpick::planning {

std::optional<std::pair<double, double>> box_sweep_interval(const OrientedBox& moving, const Eigen::Vector3d& d,
                                                            const OrientedBox& fixed) {
  const Eigen::Matrix3d A = moving.X_AB.linear();
  const Eigen::Matrix3d B = fixed.X_AB.linear();
  const Eigen::Vector3d c = fixed.X_AB.translation() - moving.X_AB.translation();
  double t0 = 0.0, t1 = 1.0;
  auto axis_test = [&](const Eigen::Vector3d& n) {
    const double nn = n.squaredNorm();
    if (nn < 1e-18) return true;  // parallel edges: the face axes cover this case
    const double ra = moving.half_extents.dot((A.transpose() * n).cwiseAbs());
    const double rb = fixed.half_extents.dot((B.transpose() * n).cwiseAbs());
    const double r = ra + rb;
    const double s = c.dot(n);  // fixed centre relative to moving centre, along n
    const double v = d.dot(n);
    // Overlap along n at time t: |s - t v| <= r.
    if (std::abs(v) < 1e-15 * std::sqrt(nn)) return std::abs(s) <= r;
    double a = (s - r) / v, b = (s + r) / v;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    return t0 <= t1;
  };
  for (int i = 0; i < 3; ++i)
    if (!axis_test(A.col(i)) || !axis_test(B.col(i))) return std::nullopt;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!axis_test(A.col(i).cross(B.col(j)))) return std::nullopt;
  return std::make_pair(t0, t1);
}

bool fcl_boxes_collide(const OrientedBox& a, const OrientedBox& b) {
  const fcl::Boxd ga(2.0 * a.half_extents);
  const fcl::Boxd gb(2.0 * b.half_extents);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&ga, a.X_AB, &gb, b.X_AB, request, result) > 0;
}

bool fcl_shape_box_collide(const fcl::CollisionGeometryd& shape, const Pose& X_WS, const OrientedBox& box) {
  const fcl::Boxd gb(2.0 * box.half_extents);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&shape, X_WS, &gb, box.X_AB, request, result) > 0;
}

void build_collision_cache(RobotModel& robot) {
  auto cache = std::make_shared<RobotCollisionCache>();
  cache->links.resize(robot.links.size());
  for (std::size_t l = 0; l < robot.links.size(); ++l) {
    for (const LinkShape& s : robot.links[l].shapes) {
      RobotCollisionCache::Shape out;
      out.X_LS = s.X_LS;
      switch (s.kind) {
        case LinkShape::Kind::kBox:
          out.geometry = std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
          out.bounding_radius = s.half_extents.norm();
          break;
        case LinkShape::Kind::kCylinder:
          out.geometry = std::make_shared<fcl::Cylinderd>(s.radius, s.length);
          out.bounding_radius = std::hypot(s.radius, 0.5 * s.length);
          break;
        case LinkShape::Kind::kSphere:
          out.geometry = std::make_shared<fcl::Sphered>(s.radius);
          out.bounding_radius = s.radius;
          break;
        case LinkShape::Kind::kMesh: {
          auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
          std::vector<fcl::Triangle> tris;
          tris.reserve(s.triangles.size());
          for (const auto& t : s.triangles) tris.emplace_back(t[0], t[1], t[2]);
          bvh->beginModel(static_cast<int>(tris.size()), static_cast<int>(s.vertices_S.size()));
          bvh->addSubModel(s.vertices_S, tris);
          bvh->endModel();
          for (const auto& v : s.vertices_S) out.bounding_radius = std::max(out.bounding_radius, v.norm());
          out.geometry = bvh;
          break;
        }
      }
      out.geometry->computeLocalAABB();
      cache->links[l].push_back(std::move(out));
    }
  }
  robot.collision = cache;
}

}  // namespace binpick::planning
