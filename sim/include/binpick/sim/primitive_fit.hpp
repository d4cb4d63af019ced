// Recognises convex parts that are (to a tolerance) exactly a box or a circular cylinder, so the
// physics can use Bullet's implicit shapes for them (World uses the boxes; cylinders stay hulls).
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::sim {

struct PrimitiveFit {
  enum Kind { kNone, kBox, kCylinder };
  Kind kind = kNone;
  /// Frame P of the primitive in the points' frame: origin at its centre; for a cylinder the
  /// x axis is the cylinder axis.
  Pose X_AP = Pose::Identity();
  /// Box: half sizes along P's axes. Cylinder: (half length, radius, radius), the radius giving
  /// the hull's volume.
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  /// Largest distance (m) between the primitive's surface and the hull's, as bounded by the test.
  double deviation = 0.0;
};

/// Tests whether the convex hull of `points` is a box or a cylinder within `tolerance` (m,
/// Hausdorff distance between hull and primitive). Decided from the geometry alone (the hull's
/// face normals and principal axes, its vertices against the candidate's corners or circles),
/// never from names. Returns kind = kNone otherwise (and for degenerate input).
PrimitiveFit fit_primitive(const std::vector<Eigen::Vector3d>& points, double tolerance);

}  // namespace binpick::sim
