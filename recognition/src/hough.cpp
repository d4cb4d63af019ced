// Sparse orientation accumulator over rotation vectors.
#include "hough.hpp"

#include "binpick/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace binpick::recognition {

HoughSpace::HoughSpace(double bin) : bin_(bin) {
  require_input(std::isfinite(bin) && bin >= 0.005 && bin <= M_PI,
                "recognition.hough_bin: expected a bin size in [0.005, pi] rad, got " + std::to_string(bin));
  n_ = static_cast<int>(std::ceil(2.0 * M_PI / bin_ - 1e-9));
}

std::array<int, 3> HoughSpace::cell_of(const Eigen::Matrix3d& R) const {
  const Eigen::AngleAxisd aa(R);
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>(std::floor((r[k] + M_PI) / bin_)), 0, n_ - 1);
  return c;
}

std::int64_t HoughSpace::key(const std::array<int, 3>& c) const {
  return (static_cast<std::int64_t>(c[0]) * n_ + c[1]) * n_ + c[2];
}

std::array<int, 3> HoughSpace::cell(std::int64_t k) const {
  return {static_cast<int>(k / (static_cast<std::int64_t>(n_) * n_)), static_cast<int>((k / n_) % n_), static_cast<int>(k % n_)};
}

Eigen::Vector3d HoughSpace::cell_center(const std::array<int, 3>& c) const {
  return {(c[0] + 0.5) * bin_ - M_PI, (c[1] + 0.5) * bin_ - M_PI, (c[2] + 0.5) * bin_ - M_PI};
}

void HoughSpace::add(const Eigen::Matrix3d& R, int vote_index) {
  cells_[key(cell_of(R))].push_back(vote_index);
  ++vote_count_;
}

const std::vector<int>& HoughSpace::votes_in(const std::array<int, 3>& c) const {
  static const std::vector<int> kEmpty;
  for (int k = 0; k < 3; ++k)
    if (c[k] < 0 || c[k] >= n_) return kEmpty;
  const auto it = cells_.find(key(c));
  return it == cells_.end() ? kEmpty : it->second;
}

std::size_t HoughSpace::bytes() const {
  // Hash node (key, vector header, next pointer, cached hash) + bucket pointer + vote indices.
  const std::size_t node = sizeof(std::int64_t) + sizeof(std::vector<int>) + 2 * sizeof(void*);
  return cells_.size() * node + cells_.bucket_count() * sizeof(void*) + vote_count_ * sizeof(int);
}

std::size_t HoughSpace::dense_bytes() const { return static_cast<std::size_t>(n_) * n_ * n_ * sizeof(std::int32_t); }

}  // namespace binpick::recognition
