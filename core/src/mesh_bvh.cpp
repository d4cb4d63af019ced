#include "binpick/core/mesh_bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace binpick {
namespace {

constexpr int kLeafSize = 4;

// Slab test: does the ray enter the box for some t in [t_min, t_max]?
bool ray_meets_aabb(const Aabb& box, const Eigen::Vector3d& origin, const Eigen::Vector3d& inv_dir, double t_min, double t_max) {
  for (int k = 0; k < 3; ++k) {
    double t0 = (box.min[k] - origin[k]) * inv_dir[k];
    double t1 = (box.max[k] - origin[k]) * inv_dir[k];
    if (t0 > t1) std::swap(t0, t1);
    // A NaN (origin on a slab plane, direction parallel to it) keeps the interval unchanged.
    if (t0 > t_min) t_min = t0;
    if (t1 < t_max) t_max = t1;
    if (t_min > t_max) return false;
  }
  return true;
}

bool aabbs_overlap(const Aabb& a, const Aabb& b) {
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

// Möller–Trumbore, from either side: the ray parameter of the hit, or NaN.
double ray_triangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const Eigen::Vector3d& v0,
                    const Eigen::Vector3d& v1, const Eigen::Vector3d& v2) {
  constexpr double kMiss = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d e1 = v1 - v0, e2 = v2 - v0;
  const Eigen::Vector3d p = direction.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return kMiss;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = origin - v0;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return kMiss;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = direction.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return kMiss;
  return e2.dot(q) * inv;
}

}  // namespace

bool triangle_overlaps_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                           const Eigen::Vector3d& h) {
  // Separated along `axis` when the triangle's projection lies at or beyond the box's radius.
  const auto separated = [&](const Eigen::Vector3d& axis) {
    const double pa = axis.dot(a), pb = axis.dot(b), pc = axis.dot(c);
    const double r = h.dot(axis.cwiseAbs());
    return std::min({pa, pb, pc}) >= r || std::max({pa, pb, pc}) <= -r;
  };
  for (int k = 0; k < 3; ++k)
    if (separated(Eigen::Vector3d::Unit(k))) return false;
  const Eigen::Vector3d edges[3] = {b - a, c - b, a - c};
  const Eigen::Vector3d normal = edges[0].cross(edges[1]);
  if (normal.squaredNorm() > 0 && separated(normal)) return false;
  for (int k = 0; k < 3; ++k)
    for (const auto& e : edges) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k).cross(e);
      if (axis.squaredNorm() > 1e-30 && separated(axis)) return false;
    }
  return true;
}

MeshBvh::MeshBvh(const TriangleMesh& mesh) : mesh_(mesh) {
  const int n = static_cast<int>(mesh_.triangles.size());
  order_.resize(static_cast<std::size_t>(n));
  centroids_.resize(static_cast<std::size_t>(n));
  for (int t = 0; t < n; ++t) {
    order_[static_cast<std::size_t>(t)] = t;
    const auto& f = mesh_.triangles[static_cast<std::size_t>(t)];
    centroids_[static_cast<std::size_t>(t)] = (mesh_.vertices[f[0]] + mesh_.vertices[f[1]] + mesh_.vertices[f[2]]) / 3.0;
  }
  nodes_.reserve(static_cast<std::size_t>(2 * (n / kLeafSize + 1)));
  if (n > 0) build(0, n);
}

int MeshBvh::build(int begin, int end) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Aabb box, centres;
  for (int i = begin; i < end; ++i) {
    const int t = order_[static_cast<std::size_t>(i)];
    for (int k = 0; k < 3; ++k) box.extend(mesh_.vertices[mesh_.triangles[static_cast<std::size_t>(t)][k]]);
    centres.extend(centroids_[static_cast<std::size_t>(t)]);
  }
  nodes_[static_cast<std::size_t>(index)].box = box;
  if (end - begin <= kLeafSize) {
    nodes_[static_cast<std::size_t>(index)].first = begin;
    nodes_[static_cast<std::size_t>(index)].count = end - begin;
    return index;
  }
  int axis = 0;
  centres.size().maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  // Ties by triangle index: the tree, and so every query's order of work, is deterministic.
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int p, int q) {
    const double cp = centroids_[static_cast<std::size_t>(p)][axis], cq = centroids_[static_cast<std::size_t>(q)][axis];
    return cp < cq || (cp == cq && p < q);
  });
  build(begin, mid);  // the left child is index + 1
  const int right = build(mid, end);
  nodes_[static_cast<std::size_t>(index)].first = right;
  nodes_[static_cast<std::size_t>(index)].count = 0;
  return index;
}

void MeshBvh::ray_hits(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max,
                       std::vector<RayHit>& hits) const {
  hits.clear();
  if (nodes_.empty()) return;
  const Eigen::Vector3d inv_dir = direction.cwiseInverse();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
    if (!ray_meets_aabb(node.box, origin, inv_dir, t_min, t_max)) continue;
    if (node.count == 0) {
      const int self = static_cast<int>(&node - nodes_.data());
      stack[top++] = node.first;
      stack[top++] = self + 1;
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      const int t = order_[static_cast<std::size_t>(i)];
      const auto& f = mesh_.triangles[static_cast<std::size_t>(t)];
      const double tt = ray_triangle(origin, direction, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
      if (tt > t_min && tt < t_max) hits.push_back({tt, t});
    }
  }
  std::sort(hits.begin(), hits.end(),
            [](const RayHit& a, const RayHit& b) { return a.t < b.t || (a.t == b.t && a.triangle < b.triangle); });
}

template <class OnTriangle>
bool MeshBvh::visit_box(const OrientedBox& box, OnTriangle&& on_triangle) const {
  if (nodes_.empty()) return false;
  const Pose X_BO = box.X_AB.inverse();
  const Eigen::Matrix3d R = box.X_AB.linear();
  const Eigen::Matrix3d R_abs = R.cwiseAbs();
  const Eigen::Vector3d centre = box.X_AB.translation();
  // A node is skipped when its box and the query box are apart along an axis of either box (the
  // query box's own axes cull far better than its bounding box for long, turned boxes).
  const auto node_apart = [&](const Aabb& node) {
    const Eigen::Vector3d d = 0.5 * (node.min + node.max) - centre;
    const Eigen::Vector3d e = 0.5 * (node.max - node.min);
    for (int k = 0; k < 3; ++k)
      if (std::abs(R.col(k).dot(d)) > box.half_extents[k] + R_abs.col(k).dot(e)) return true;
    return false;
  };
  Aabb bounds;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner((k & 1) ? box.half_extents.x() : -box.half_extents.x(),
                                 (k & 2) ? box.half_extents.y() : -box.half_extents.y(),
                                 (k & 4) ? box.half_extents.z() : -box.half_extents.z());
    bounds.extend(box.X_AB * corner);
  }
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const int index = stack[--top];
    const Node& node = nodes_[static_cast<std::size_t>(index)];
    if (!aabbs_overlap(node.box, bounds) || node_apart(node.box)) continue;
    if (node.count == 0) {
      stack[top++] = node.first;
      stack[top++] = index + 1;
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      const int t = order_[static_cast<std::size_t>(i)];
      const auto& f = mesh_.triangles[static_cast<std::size_t>(t)];
      if (triangle_overlaps_box(X_BO * mesh_.vertices[f[0]], X_BO * mesh_.vertices[f[1]], X_BO * mesh_.vertices[f[2]],
                                box.half_extents) &&
          on_triangle(t))
        return true;
    }
  }
  return false;
}

bool MeshBvh::intersects(const OrientedBox& box) const {
  return visit_box(box, [](int) { return true; });
}

void MeshBvh::triangles_in(const OrientedBox& box, std::vector<int>& triangles) const {
  triangles.clear();
  visit_box(box, [&](int t) {
    triangles.push_back(t);
    return false;
  });
  std::sort(triangles.begin(), triangles.end());
}

bool MeshBvh::ray_meets_any(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max,
                            const std::vector<int>& triangles) const {
  for (const int t : triangles) {
    const auto& f = mesh_.triangles[static_cast<std::size_t>(t)];
    const double tt = ray_triangle(origin, direction, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
    if (tt > t_min && tt < t_max) return true;
  }
  return false;
}

}  // namespace binpick
