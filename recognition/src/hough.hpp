// The 3-D orientation Hough space (paper §4) and its peaks. Parametrization: the rotation vector
// r = angle·axis of the symmetry-folded R_CO, in the cube [-pi, pi]^3 cut into cells of `bin` rad
// per axis (36^3 cells at 10°). Cells are uniform in r, not in SO(3): near angle pi a cell spans
// about 0.64 bin across the axis. The accumulator is sparse (only occupied cells are stored).
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"
#include "pairs.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace binpick::recognition {

class HoughSpace {
 public:
  /// Throws InputError unless 0.005 <= bin <= pi (rad).
  explicit HoughSpace(double bin);

  /// Adds vote `vote_index` at the rotation R (already folded by the model's symmetries).
  void add(const Eigen::Matrix3d& R, int vote_index);

  [[nodiscard]] std::array<int, 3> cell_of(const Eigen::Matrix3d& R) const;
  [[nodiscard]] std::int64_t key(const std::array<int, 3>& c) const;
  [[nodiscard]] std::array<int, 3> cell(std::int64_t key) const;
  [[nodiscard]] Eigen::Vector3d cell_center(const std::array<int, 3>& c) const;
  /// Vote indices in a cell (empty when the cell is not occupied).
  [[nodiscard]] const std::vector<int>& votes_in(const std::array<int, 3>& c) const;
  [[nodiscard]] const std::unordered_map<std::int64_t, std::vector<int>>& cells() const { return cells_; }

  [[nodiscard]] int cells_per_axis() const { return n_; }
  [[nodiscard]] double bin() const { return bin_; }
  /// Memory of the sparse accumulator actually used (nodes, buckets, vote lists), bytes.
  [[nodiscard]] std::size_t bytes() const;
  /// Memory a dense int32 array over all cells would need, bytes.
  [[nodiscard]] std::size_t dense_bytes() const;

 private:
  double bin_;
  int n_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
  std::size_t vote_count_ = 0;
};

/// A peak: a local maximum of the accumulator (votes summed over the 3x3x3 neighbourhood), with
/// the votes within 1.5 bins (symmetry-aware geodesic distance) that no higher peak claimed.
struct Peak {
  int model = 0;
  Eigen::Matrix3d R_CO = Eigen::Matrix3d::Identity();         ///< chordal mean of the member votes
  Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();  ///< of the peak's cell centre
  std::vector<int> votes;                                     ///< indices into the model's votes
  bool high = false;
  [[nodiscard]] int height() const { return static_cast<int>(votes.size()); }
};

/// Local maxima with at least low_threshold votes, highest first (ties: lower cell key first).
/// Peaks closer than 1.5 bins (modulo symmetry) to a higher one are merged into it.
std::vector<Peak> find_peaks(const HoughSpace& hough, const std::vector<Vote>& votes, const ObjectModel& model, int model_index,
                             const RecognitionParams& params);

/// The rotation of vote v re-expressed for the peak: R_peak·S^T with S the symmetry that brings
/// v's raw rotation closest to R_peak, so that v's feature correspondences hold under it.
Eigen::Matrix3d rotation_for_vote(const Eigen::Matrix3d& R_peak, const Vote& v, const ObjectModel& model);

}  // namespace binpick::recognition
