// Internal: FCL geometry for link shapes and environment boxes, and the box-sweep query.
// FCL stays inside planning/src (never in a public header).
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/planning/robot_model.hpp"

#include <fcl/geometry/collision_geometry.h>

#include <memory>
#include <optional>
#include <vector>

namespace binpick::planning {

struct RobotCollisionCache {
  struct Shape {
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    Pose X_LS;
    double bounding_radius = 0.0;  ///< around the shape origin, for a cheap reject
  };
  std::vector<std::vector<Shape>> links;  ///< indexed like RobotModel::links
};

/// Interval [t_in, t_out] ⊂ [0, 1] during which `moving` (at t = 0) translated by t·d overlaps
/// `fixed`, exact for oriented boxes of constant orientation (separating axes: the 15 axes of
/// the box pair do not change under translation). nullopt when they never overlap.
std::optional<std::pair<double, double>> box_sweep_interval(const OrientedBox& moving, const Eigen::Vector3d& d,
                                                            const OrientedBox& fixed);

/// FCL discrete test between two oriented boxes.
bool fcl_boxes_collide(const OrientedBox& a, const OrientedBox& b);

/// FCL discrete test between a link shape at X_WS and an oriented box.
bool fcl_shape_box_collide(const fcl::CollisionGeometryd& shape, const Pose& X_WS, const OrientedBox& box);

}  // namespace binpick::planning
