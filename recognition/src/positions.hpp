// Positions (paper §4–5): with the orientation of a peak known, each vote's two feature
// correspondences put the object's origin on a line (two planes) or at a point; the model's
// rectangles bound the line; clustering the lines separates objects with the same orientation.
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/recognition/features.hpp"
#include "hough.hpp"
#include "pairs.hpp"

#include <Eigen/Core>

#include <vector>

namespace binpick::recognition {

/// The set of translations t (of X_CO) a vote allows: point_C + s·direction_C, s in [s_min, s_max]
/// (direction zero: a single point). A·t = b are the vote's linear constraints (unit rows).
struct VoteLine {
  int vote = -1;
  bool valid = false;
  Eigen::Vector3d point_C = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction_C = Eigen::Vector3d::Zero();
  double s_min = 0.0;
  double s_max = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, 3> A;
  Eigen::VectorXd b;
  [[nodiscard]] bool is_point() const { return direction_C.isZero(); }
};

/// The line of vote `vote_index` under rotation R_vote (see rotation_for_vote). The bound along
/// the line is where every corner of each visible patch's covering rectangle lies inside its model
/// face's rectangle (within `slack` m); when no such place exists the patch centres are used, and
/// when even that fails the vote is invalid (its correspondences contradict the model).
VoteLine vote_line(const Vote& vote, int vote_index, const Eigen::Matrix3d& R_vote, const ObjectModel& model,
                   const SceneFeatures& scene, double slack);

/// Distance from t to the (slack-extended) segment of a vote line.
double distance_to_line(const VoteLine& line, const Eigen::Vector3d& t, double slack);

/// One position cluster of a peak: the translation of X_CO, its supporting votes, and whether the
/// members' constraints fix all three coordinates; if not, the free direction and the bound along
/// it (t_CO + s·free_direction_C, s in [s_min, s_max]).
struct PositionCluster {
  Eigen::Matrix3d R_CO = Eigen::Matrix3d::Identity();  ///< chordal mean of the members' rotations
  Eigen::Vector3d t_CO = Eigen::Vector3d::Zero();
  std::vector<int> votes;  ///< indices into the model's votes
  bool determined = false;
  Eigen::Vector3d free_direction_C = Eigen::Vector3d::Zero();
  double s_min = 0.0;
  double s_max = 0.0;
  int invalid_votes = 0;  ///< votes of the peak whose line was empty (only set on the first cluster)
};

/// Least squares over the stacked constraints, pulled weakly towards `prior` along directions the
/// constraints leave free.
Eigen::Vector3d solve_translation(const std::vector<const VoteLine*>& lines, const Eigen::Vector3d& prior);

/// Greedy clustering of a peak's vote lines: the candidate point (line/line closest points and line
/// midpoints) within `radius` of most lines starts a cluster; least squares over its members gives
/// the position; repeat on the remaining lines. Largest clusters first. Each cluster's rotation is
/// re-estimated from its own members (stray votes within the peak's radius do not bias it) and its
/// lines recomputed with it before the least squares.
std::vector<PositionCluster> cluster_positions(const Peak& peak, const std::vector<Vote>& votes, const ObjectModel& model,
                                               const SceneFeatures& scene, double radius, double slack);

}  // namespace binpick::recognition
