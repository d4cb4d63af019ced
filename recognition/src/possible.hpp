// Possible objects (paper §5): low peaks whose votes' positions agree become objects with a known
// orientation and a position bounded along one line, sampled at representative positions.
#pragma once

#include "positions.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::recognition {

/// The paper's conflict check: a low peak with `valid_votes` votes whose lines are not empty (a
/// vote whose patches cannot fit their faces is ruled out, not conflicting) is kept when its
/// largest position cluster (clustered with conflict_tolerance) holds at least two thirds of them.
bool low_peak_consistent(const std::vector<PositionCluster>& clusters, int valid_votes);

/// Representative translations every `interval` m along the cluster's bound (centred in it; one
/// when the position is determined or the bound is shorter than the interval), at most `max_count`.
std::vector<Eigen::Vector3d> representative_positions(const PositionCluster& cluster, double interval, int max_count = 64);

}  // namespace binpick::recognition
