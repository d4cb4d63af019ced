// Near-symmetries: half turns that map most of a model onto itself, found from surface samples.
#include "flips.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace binpick::recognition {

namespace {

// Samples hashed into cubes of `cell` m, for nearest-neighbour tests within one cell.
class SampleGrid {
 public:
  SampleGrid(const std::vector<Eigen::Vector3d>& points, double cell) : points_(points), cell_(cell) {
    for (std::size_t i = 0; i < points.size(); ++i) cells_[key(index(points[i]))].push_back(static_cast<int>(i));
  }
  [[nodiscard]] bool near(const Eigen::Vector3d& p, double tol) const {
    const Eigen::Vector3i c = index(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int i : it->second)
            if ((points_[i] - p).squaredNorm() <= tol * tol) return true;
        }
    return false;
  }

 private:
  [[nodiscard]] Eigen::Vector3i index(const Eigen::Vector3d& p) const {
    return {static_cast<int>(std::floor(p.x() / cell_)), static_cast<int>(std::floor(p.y() / cell_)),
            static_cast<int>(std::floor(p.z() / cell_))};
  }
  static std::int64_t key(const Eigen::Vector3i& c) {
    return ((static_cast<std::int64_t>(c.x()) + (1 << 20)) << 42) | ((static_cast<std::int64_t>(c.y()) + (1 << 20)) << 21) |
           (static_cast<std::int64_t>(c.z()) + (1 << 20));
  }
  const std::vector<Eigen::Vector3d>& points_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

}  // namespace

std::vector<NearSymmetry> near_symmetries(const ObjectModel& model, const SurfaceSamples& samples,
                                          const SurfaceSamples& reference, double tol, double min_fraction) {
  std::vector<NearSymmetry> out;
  if (samples.p_O.empty() || reference.p_O.empty() || !(tol > 0.0)) return out;
  const SampleGrid grid(reference.p_O, tol);
  const Eigen::Matrix3d R_OB = model.boundary_box.X_AB.linear();
  const std::vector<Eigen::Vector3d> centres = {model.boundary_box.X_AB.translation(), Eigen::Vector3d::Zero()};
  for (const auto& c : centres)
    for (int axis = 0; axis < 3; ++axis) {
      Pose S = Pose::Identity();
      S.linear() = Eigen::AngleAxisd(M_PI, R_OB.col(axis)).toRotationMatrix();
      S.translation() = c - S.linear() * c;
      bool duplicate = false;
      for (const auto& o : out)
        if ((o.S_O.matrix() - S.matrix()).cwiseAbs().maxCoeff() < 1e-6) duplicate = true;
      if (duplicate) continue;
      NearSymmetry ns;
      ns.S_O = S;
      ns.distinct.spacing = samples.spacing;
      for (std::size_t i = 0; i < samples.p_O.size(); ++i) {
        const Eigen::Vector3d q = S * samples.p_O[i];
        if (!grid.near(q, tol)) {
          ns.distinct.p_O.push_back(samples.p_O[i]);
          ns.distinct.n_O.push_back(samples.n_O[i]);
        }
      }
      group_samples(ns.distinct);
      ns.symmetric_fraction = 1.0 - static_cast<double>(ns.distinct.p_O.size()) / samples.p_O.size();
      if (ns.symmetric_fraction >= min_fraction && !ns.distinct.p_O.empty()) out.push_back(std::move(ns));
    }
  return out;
}

double distinct_score(const NearSymmetry& s, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                      double inlier_tol, double through_margin, double through_weight) {
  const DepthSupport d = depth_support(s.distinct, X_CO, depth, K, inlier_tol, through_margin);
  return d.inliers - through_weight * d.through;
}

}  // namespace binpick::recognition
