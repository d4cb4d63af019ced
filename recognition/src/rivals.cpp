// Rival poses of one object: the single-face pose that explains the seen surface worse gives way.
#include "rivals.hpp"

#include "pairs.hpp"

#include <algorithm>
#include <iterator>

namespace binpick::recognition {

std::vector<char> beaten_rivals(const std::vector<RivalPose>& poses, const std::vector<std::vector<Eigen::Matrix3d>>& symmetries,
                                const RivalParams& params) {
  std::vector<char> beaten(poses.size(), 0);
  std::vector<std::int32_t> shared;
  for (std::size_t i = 0; i < poses.size(); ++i)
    for (std::size_t j = i + 1; j < poses.size(); ++j) {
      const RivalPose &a = poses[i], &b = poses[j];
      if (a.model != b.model || !(a.single_face || b.single_face)) continue;
      // Cheapest first: most pairs of a frame lie apart in the image (disjoint cell ranges).
      if (a.cells.empty() || b.cells.empty() || a.cells.back() < b.cells.front() || b.cells.back() < a.cells.front()) continue;
      shared.clear();
      std::set_intersection(a.cells.begin(), a.cells.end(), b.cells.begin(), b.cells.end(), std::back_inserter(shared));
      const double smaller = static_cast<double>(std::min(a.cells.size(), b.cells.size()));
      if (shared.size() < static_cast<std::size_t>(params.min_shared) ||
          static_cast<double>(shared.size()) < params.min_overlap * smaller)
        continue;
      if (symmetric_rotation_angle(a.R_CO, b.R_CO, symmetries[a.model]) < params.min_angle) continue;
      if (a.single_face && a.score + params.margin < b.score)
        beaten[i] = 1;
      else if (b.single_face && b.score + params.margin < a.score)
        beaten[j] = 1;
    }
  return beaten;
}

}  // namespace binpick::recognition
