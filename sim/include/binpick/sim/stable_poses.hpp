// Statically stable resting orientations of a rigid object on a horizontal floor (the paper's
// simulation layout lays objects apart in such poses).
#pragma once

#include "binpick/core/mesh.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::sim {

/// One way to rest: the object rotation R_WO (a rotation about the world z axis can follow),
/// the height of the object origin above the floor, and a weight (face area times stability
/// margin) for sampling.
struct RestingPose {
  Eigen::Matrix3d R_WO = Eigen::Matrix3d::Identity();
  double origin_height = 0.0;
  double weight = 0.0;
};

/// Every hull face whose centre-of-mass projection lies inside it by at least `min_margin` (m),
/// sorted by decreasing weight. `points_O` = the object's vertices (convex parts), `com_O` its
/// centre of mass. Empty for a degenerate point set.
std::vector<RestingPose> stable_resting_poses(const std::vector<Eigen::Vector3d>& points_O, const Eigen::Vector3d& com_O,
                                              double min_margin = 0.002);

}  // namespace binpick::sim
