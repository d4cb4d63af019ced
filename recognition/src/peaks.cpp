// Peak search in the orientation accumulator: 3x3x3 neighbourhood sums, local maxima with
// deterministic ties, symmetry-aware merging and vote membership.
#include "hough.hpp"

#include <Eigen/Geometry>

#include <algorithm>

namespace binpick::recognition {

namespace {

template <typename F>
void for_neighbours(const std::array<int, 3>& c, int radius, F&& f) {
  for (int dx = -radius; dx <= radius; ++dx)
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dz = -radius; dz <= radius; ++dz) f(std::array<int, 3>{c[0] + dx, c[1] + dy, c[2] + dz});
}

Eigen::Matrix3d aligned(const Eigen::Matrix3d& R_ref, const Vote& v, const ObjectModel& model) {
  const int s = closest_symmetry(R_ref, v.R_CO_folded, model.symmetries);
  return model.symmetries.empty() ? v.R_CO_folded : Eigen::Matrix3d(v.R_CO_folded * model.symmetries[s]);
}

Eigen::Matrix3d chordal_mean(const Eigen::Matrix3d& R_ref, const std::vector<int>& ids, const std::vector<Vote>& votes,
                             const ObjectModel& model) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int i : ids) sum += aligned(R_ref, votes[i], model);
  return nearest_rotation(sum);
}

}  // namespace

Eigen::Matrix3d rotation_for_vote(const Eigen::Matrix3d& R_peak, const Vote& v, const ObjectModel& model) {
  const int s = closest_symmetry(R_peak, v.R_CO, model.symmetries);
  return model.symmetries.empty() ? R_peak : Eigen::Matrix3d(R_peak * model.symmetries[s].transpose());
}

std::vector<Peak> find_peaks(const HoughSpace& hough, const std::vector<Vote>& votes, const ObjectModel& model, int model_index,
                             const RecognitionParams& params) {
  struct Candidate {
    std::int64_t key;
    int sum;
  };
  const double radius = 1.5 * hough.bin();
  const RotationAngleBound within_radius(radius), within_core(0.5 * hough.bin());
  std::vector<char> claimed(votes.size(), 0);
  std::vector<Peak> peaks;
  auto unclaimed_in = [&](const std::array<int, 3>& q) {
    int n = 0;
    for (int i : hough.votes_in(q)) n += claimed[i] ? 0 : 1;
    return n;
  };
  // Rounds: a cell next to a stronger maximum is no local maximum, but its votes may lie beyond
  // that peak's radius; later rounds find maxima among the votes no peak has claimed.
  for (int round = 0; round < 8; ++round) {
    std::unordered_map<std::int64_t, int> sum_of;
    for (const auto& [k, ids] : hough.cells()) {
      if (unclaimed_in(hough.cell(k)) == 0) continue;
      int s = 0;
      for_neighbours(hough.cell(k), 1, [&](const std::array<int, 3>& q) { s += unclaimed_in(q); });
      sum_of[k] = s;
    }
    std::vector<Candidate> sums;
    for (const auto& [k, s] : sum_of) {
      const auto c = hough.cell(k);
      bool is_max = true;
      for_neighbours(c, 1, [&](const std::array<int, 3>& q) {
        if (!is_max) return;
        for (int d = 0; d < 3; ++d)
          if (q[d] < 0 || q[d] >= hough.cells_per_axis()) return;
        const std::int64_t kq = hough.key(q);
        const auto it = sum_of.find(kq);
        if (kq == k || it == sum_of.end()) return;
        if (it->second > s || (it->second == s && kq < k)) is_max = false;
      });
      if (is_max && s >= params.low_threshold) sums.push_back({k, s});
    }
    std::sort(sums.begin(), sums.end(),
              [](const Candidate& a, const Candidate& b) { return a.sum != b.sum ? a.sum > b.sum : a.key < b.key; });
    const std::size_t before = peaks.size();
    for (const auto& cand : sums) {
      const auto c = hough.cell(cand.key);
      std::vector<int> near;
      for_neighbours(c, 1, [&](const std::array<int, 3>& q) {
        for (int i : hough.votes_in(q))
          if (!claimed[i]) near.push_back(i);
      });
      if (static_cast<int>(near.size()) < params.low_threshold) continue;
      int ref = -1;
      for (int i : hough.votes_in(c))
        if (!claimed[i]) {
          ref = i;
          break;
        }
      if (ref < 0) continue;
      // Seed: the neighbourhood's mean; when a stronger peak's votes pull that mean into it, the
      // cell's own unclaimed votes.
      std::vector<int> own;
      for (int i : hough.votes_in(c))
        if (!claimed[i]) own.push_back(i);
      auto merged = [&](const Eigen::Matrix3d& R) -> Peak* {
        for (auto& p : peaks)
          if (within_radius.below(p.R_CO, R, model.symmetries)) return &p;
        return nullptr;
      };
      Eigen::Matrix3d seed = chordal_mean(votes[ref].R_CO_folded, near, votes, model);
      if (merged(seed)) seed = chordal_mean(votes[ref].R_CO_folded, own, votes, model);
      if (Peak* into = merged(seed)) {
        // Same orientation as a stronger peak but far from it in r (the cube wraps at angle pi):
        // its votes join that peak.
        for (int i : near)
          if (!claimed[i] && within_radius.at_most(into->R_CO, votes[i].R_CO_folded, model.symmetries)) {
            into->votes.push_back(i);
            claimed[i] = 1;
          }
        std::sort(into->votes.begin(), into->votes.end());
        into->high = into->height() >= params.high_threshold;
        continue;
      }
      Peak peak;
      peak.model = model_index;
      for_neighbours(c, 2, [&](const std::array<int, 3>& q) {
        for (int i : hough.votes_in(q))
          if (!claimed[i] && within_radius.at_most(seed, votes[i].R_CO_folded, model.symmetries)) peak.votes.push_back(i);
      });
      if (peak.height() < params.low_threshold) continue;
      std::sort(peak.votes.begin(), peak.votes.end());
      for (int i : peak.votes) claimed[i] = 1;
      // The rotation from the votes near the seed only: stray votes at the rim would bias the mean.
      std::vector<int> core;
      for (int i : peak.votes)
        if (within_core.at_most(seed, votes[i].R_CO_folded, model.symmetries)) core.push_back(i);
      peak.R_CO = chordal_mean(seed, core.empty() ? peak.votes : core, votes, model);
      peak.rotation_vector = hough.cell_center(c);
      peak.high = peak.height() >= params.high_threshold;
      peaks.push_back(std::move(peak));
    }
    if (peaks.size() == before) break;
  }
  std::stable_sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.height() > b.height(); });
  return peaks;
}

}  // namespace binpick::recognition
