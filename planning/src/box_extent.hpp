// Internal: how far an oriented box reaches along world z (ranking by top, lines clearing the rim).
#pragma once

#include "binpick/core/geometry.hpp"

#include <cmath>

namespace binpick::planning {

/// Centre z ± the projections of the half extents on z: the box's extreme corners without
/// enumerating them.
inline double extreme_z(const OrientedBox& b, double sign) {
  const Eigen::Matrix3d& R = b.X_AB.linear();
  const double reach =
      std::abs(R(2, 0)) * b.half_extents.x() + std::abs(R(2, 1)) * b.half_extents.y() + std::abs(R(2, 2)) * b.half_extents.z();
  return b.X_AB.translation().z() + sign * reach;
}
inline double lowest_z(const OrientedBox& b) { return extreme_z(b, -1.0); }
inline double highest_z(const OrientedBox& b) { return extreme_z(b, 1.0); }

}  // namespace binpick::planning
