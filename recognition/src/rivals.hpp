// Rival poses of one object (beyond the paper): two verified poses turned differently that the
// image confirms on mostly the same pixels explain one object, and at most one of them is right.
#pragma once
#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace binpick::recognition {

/// A verified pose as the rivalry sees it.
struct RivalPose {
  int model = 0;
  Eigen::Matrix3d R_CO = Eigen::Matrix3d::Identity();
  bool single_face = false;  ///< posed from one whole face, without pair votes
  /// Confirmed minus contradicted samples, minus those the seen surface hides (twin_score()).
  double score = 0.0;
  std::vector<std::int32_t> cells;  ///< image cells of its confirmed samples, sorted, unique
};

struct RivalParams {
  double min_angle = 0.35;   ///< rad (symmetry-aware) between rivals: closer ones are one pose
  double min_overlap = 0.5;  ///< shared cells, as a fraction of the smaller pose's
  int min_shared = 10;       ///< and at least this many
  double margin = 8.0;       ///< score a rival must lead by
};

/// Which poses lose to a rival: a single-face pose that shares its confirmed cells with a pose
/// scoring more by `margin` (a pose from pair votes is not displaced this way: measured on the
/// ideal heaps, letting it lose cost one correct object and added one false). One flag per pose.
/// `symmetries[m]` are model m's symmetries; a pose's model index must be valid.
std::vector<char> beaten_rivals(const std::vector<RivalPose>& poses, const std::vector<std::vector<Eigen::Matrix3d>>& symmetries,
                                const RivalParams& params);

}  // namespace binpick::recognition
