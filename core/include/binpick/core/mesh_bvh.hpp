// Spatial queries on a triangle mesh: ray casts and oriented-box overlap, answered through a
// bounding-volume hierarchy so that meshes of tens of thousands of triangles are queried in µs.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick {

/// Where a ray meets a triangle: the ray parameter t (distance for a unit direction) and the
/// triangle's index in the mesh.
struct RayHit {
  double t = 0.0;
  int triangle = -1;
};

/// An axis-aligned box tree over the triangles of one mesh (median split on the longest axis,
/// at most four triangles per leaf). Built once, then read-only: queries may run concurrently.
/// The mesh is copied, so the tree does not depend on the caller's mesh staying alive.
class MeshBvh {
 public:
  explicit MeshBvh(const TriangleMesh& mesh);

  [[nodiscard]] const TriangleMesh& mesh() const { return mesh_; }

  /// Every triangle the ray origin + t·direction meets for t in (t_min, t_max), from either
  /// side, sorted by t (ties by triangle index). `direction` need not be unit.
  void ray_hits(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max,
                std::vector<RayHit>& hits) const;

  /// True when some triangle has a point strictly inside `box` (in the mesh frame); a triangle
  /// that only touches the box's surface does not count.
  [[nodiscard]] bool intersects(const OrientedBox& box) const;

  /// The triangles with a point strictly inside `box`, sorted by index: a local set to cast many
  /// short rays against (ray_meets_any) without walking the tree for each.
  void triangles_in(const OrientedBox& box, std::vector<int>& triangles) const;

  /// Whether the ray meets one of `triangles` for t in (t_min, t_max), from either side.
  [[nodiscard]] bool ray_meets_any(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max,
                                   const std::vector<int>& triangles) const;

 private:
  struct Node {
    Aabb box;
    int first = 0;  ///< leaf: first index into order_; inner: index of the left child
    int count = 0;  ///< leaf: number of triangles; 0 = inner node (right child = left + 1)
  };
  int build(int begin, int end);
  /// Calls on_triangle(t) for each triangle overlapping `box` until it returns true (then true).
  template <class OnTriangle>
  bool visit_box(const OrientedBox& box, OnTriangle&& on_triangle) const;

  TriangleMesh mesh_;
  std::vector<Node> nodes_;
  std::vector<int> order_;  ///< triangle indices, grouped by leaf
  std::vector<Eigen::Vector3d> centroids_;
};

/// True when the triangle (a, b, c) and the box with the given half extents, centred at the
/// origin and axis-aligned, share an interior point (separating-axis test on the 13 axes).
bool triangle_overlaps_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                           const Eigen::Vector3d& half_extents);

}  // namespace binpick
