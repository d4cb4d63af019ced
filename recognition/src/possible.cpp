// Low-peak consistency and representative positions.
#include "possible.hpp"

#include <algorithm>
#include <cmath>

namespace binpick::recognition {

bool low_peak_consistent(const std::vector<PositionCluster>& clusters, int valid_votes) {
  if (clusters.empty() || valid_votes <= 0) return false;
  std::size_t largest = 0;
  for (const auto& c : clusters) largest = std::max(largest, c.votes.size());
  return 3 * static_cast<int>(largest) >= 2 * valid_votes;
}

std::vector<Eigen::Vector3d> representative_positions(const PositionCluster& cluster, double interval, int max_count) {
  if (cluster.determined || cluster.free_direction_C.isZero() || interval <= 0.0) return {cluster.t_CO};
  const double length = std::max(0.0, cluster.s_max - cluster.s_min);
  int n = static_cast<int>(std::floor(length / interval + 1e-9)) + 1;
  double step = interval;
  if (n > max_count) {
    n = std::max(1, max_count);
    step = n > 1 ? length / (n - 1) : 0.0;
  }
  const double mid = 0.5 * (cluster.s_min + cluster.s_max);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(cluster.t_CO + (mid + (i - 0.5 * (n - 1)) * step) * cluster.free_direction_C);
  return out;
}

}  // namespace binpick::recognition
