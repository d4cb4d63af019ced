// Model feature pairs and the rotation helpers used by voting, peaks and positions.
#include "pairs.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace binpick::recognition {

namespace {

struct Direction {
  FeatureRef ref;
  Eigen::Vector3d dir;
};

std::vector<Direction> usable_directions(const ObjectModel& model) {
  std::vector<Direction> out;
  for (std::size_t i = 0; i < model.planes.size(); ++i)
    if (!model.planes[i].ignore)
      out.push_back({{FeatureType::kPlane, static_cast<int>(i)}, model.planes[i].normal_O.normalized()});
  for (std::size_t i = 0; i < model.cylinders.size(); ++i)
    if (!model.cylinders[i].ignore)
      out.push_back({{FeatureType::kCylinder, static_cast<int>(i)}, model.cylinders[i].axis_O.normalized()});
  return out;
}

}  // namespace

std::vector<FeaturePair> make_feature_pairs(const ObjectModel& model) {
  const auto dirs = usable_directions(model);
  std::vector<FeaturePair> pairs;
  for (std::size_t i = 0; i < dirs.size(); ++i)
    for (std::size_t j = 0; j < dirs.size(); ++j) {
      if (i == j) continue;
      const double c = std::clamp(dirs[i].dir.dot(dirs[j].dir), -1.0, 1.0);
      pairs.push_back({dirs[i].ref, dirs[j].ref, std::acos(c)});
    }
  return pairs;
}

int usable_feature_count(const ObjectModel& model) { return static_cast<int>(usable_directions(model).size()); }

Eigen::Matrix3d rotation_from_directions(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, const Eigen::Vector3d& a_C,
                                         const Eigen::Vector3d& b_C) {
  // Symmetric triad: bisector, difference and their normal, so neither direction is privileged.
  auto frame = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    Eigen::Matrix3d F;
    const Eigen::Vector3d x = (a + b).normalized();
    const Eigen::Vector3d y = (a - b).normalized();
    F.col(0) = x;
    F.col(1) = y;
    F.col(2) = x.cross(y);
    return F;
  };
  return frame(a_C, b_C) * frame(a_O, b_O).transpose();
}

double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double tr = (R_a.transpose() * R_b).trace();
  return std::acos(std::clamp(0.5 * (tr - 1.0), -1.0, 1.0));
}

namespace {

// The largest trace of R_a^T R_b S over the symmetries (first index wins ties: deterministic), and
// its S; the angle's cosine is (trace - 1) / 2.
double best_trace(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b, const std::vector<Eigen::Matrix3d>& symmetries,
                  int& best_i) {
  const Eigen::Matrix3d M = R_a.transpose() * R_b;
  double best_tr = symmetries.empty() ? M.trace() : -3.0;
  best_i = 0;
  for (std::size_t s = 0; s < symmetries.size(); ++s) {
    const double tr = (M * symmetries[s]).trace();
    if (tr > best_tr + 1e-12) {
      best_tr = tr;
      best_i = static_cast<int>(s);
    }
  }
  return std::clamp(0.5 * (best_tr - 1.0), -1.0, 1.0);
}

}  // namespace

double symmetric_rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                                const std::vector<Eigen::Matrix3d>& symmetries, int* best) {
  int best_i = 0;
  const double c = best_trace(R_a, R_b, symmetries, best_i);
  if (best) *best = best_i;
  return std::acos(c);
}

int closest_symmetry(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b, const std::vector<Eigen::Matrix3d>& symmetries) {
  int best_i = 0;
  best_trace(R_a, R_b, symmetries, best_i);
  return best_i;
}

RotationAngleBound::RotationAngleBound(double angle) : angle_(angle), cos_(std::cos(angle)) {}

int RotationAngleBound::side(double c) const {
  // The arccosine is decreasing; 1e-9 is many orders beyond the rounding of either function.
  if (c > cos_ + 1e-9) return 1;
  if (c < cos_ - 1e-9) return -1;
  return 0;
}

bool RotationAngleBound::at_most(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                                 const std::vector<Eigen::Matrix3d>& symmetries) const {
  int best_i = 0;
  const double c = best_trace(R_a, R_b, symmetries, best_i);
  const int s = side(c);
  return s != 0 ? s > 0 : std::acos(c) <= angle_;
}

bool RotationAngleBound::below(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                               const std::vector<Eigen::Matrix3d>& symmetries) const {
  int best_i = 0;
  const double c = best_trace(R_a, R_b, symmetries, best_i);
  const int s = side(c);
  return s != 0 ? s > 0 : std::acos(c) < angle_;
}

Eigen::Matrix3d fold_symmetry(const Eigen::Matrix3d& R, const std::vector<Eigen::Matrix3d>& symmetries, int* index) {
  int best = 0;
  symmetric_rotation_angle(Eigen::Matrix3d::Identity(), R, symmetries, &best);
  if (index) *index = best;
  return symmetries.empty() ? R : Eigen::Matrix3d(R * symmetries[best]);
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace binpick::recognition
