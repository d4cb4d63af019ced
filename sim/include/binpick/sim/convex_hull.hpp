// Convex hulls and mass properties of closed meshes, used to build the physics bodies (compound of
// convex hulls) and the stable resting poses of the paper's simulation layout.
#pragma once

#include "binpick/core/mesh.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::sim {

/// Convex hull of a point set as an outward, triangulated mesh; `shrink` (m) moves every face
/// inwards (used to subtract the collision margin). Returns an empty mesh for degenerate
/// (flat, collinear, < 4 points) input.
TriangleMesh convex_hull(const std::vector<Eigen::Vector3d>& points, double shrink = 0.0);

/// The hull of `points` shrunk by `margin` (so hull + margin = the true surface) as the few
/// vertices a physics hull needs: vertices the float shrink split apart (faces that were coplanar
/// only up to round-off) are welded back. Falls back to the unshrunk hull when shrinking fails.
TriangleMesh margin_hull(const std::vector<Eigen::Vector3d>& points, double margin);

/// Volume, centre of mass and inertia (about the centre of mass, unit density) of a closed,
/// outward-oriented mesh, in the mesh's frame.
struct MassProperties {
  double volume = 0.0;
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_per_density = Eigen::Matrix3d::Zero();
};
MassProperties mass_properties(const TriangleMesh& closed_mesh);

}  // namespace binpick::sim
