// The surface samples a local pose search can count (DESIGN.md §6.7): a search that moves a pose
// only a little needs none of the samples that face away from the camera by more than it can turn.
#pragma once

#include "binpick/core/geometry.hpp"
#include "verify.hpp"

#include <Eigen/Core>

namespace binpick::recognition {

/// The samples of `all` that face the camera (depth_support's test) at some pose reachable from
/// X_CO by a turn of at most `max_turn` rad about any axis through `centre_C` followed by a shift of
/// at most `max_shift` m, in their original order. For every such pose, depth_support of the result
/// equals depth_support of `all`, field for field; the result is smaller the smaller the move.
SurfaceSamples samples_for_search(const SurfaceSamples& all, const Pose& X_CO, const Eigen::Vector3d& centre_C, double max_turn,
                                  double max_shift);

}  // namespace binpick::recognition
