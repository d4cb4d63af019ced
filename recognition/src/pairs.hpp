// Pair matching (paper §4): every unordered scene feature pair against every ordered model pair.
// A match fixes the orientation R_CO to a finite set; each element is one dot vote.
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/features.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace binpick::recognition {

/// All ordered pairs of non-ignored model features (planes and cylinders) with the angle
/// between their directions (plane normal, cylinder axis), in [0, pi].
std::vector<FeaturePair> make_feature_pairs(const ObjectModel& model);

/// Non-ignored planes + cylinders. Recognition needs at least two.
int usable_feature_count(const ObjectModel& model);

/// A scene feature: plane index or cylinder index into SceneFeatures.
struct SceneRef {
  FeatureType type = FeatureType::kPlane;
  int index = 0;
  friend bool operator==(const SceneRef&, const SceneRef&) = default;
};

/// One dot vote: two scene features matched to two model features and the rotation they fix.
/// `R_CO_folded` = R_CO · symmetries[symmetry] is the canonical representative of the rotation
/// modulo the model's symmetries (the one closest to the identity), which is what is binned.
struct Vote {
  int model = 0;
  std::array<SceneRef, 2> scene;
  std::array<FeatureRef, 2> model_feature;
  Eigen::Matrix3d R_CO = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_CO_folded = Eigen::Matrix3d::Identity();
  int symmetry = 0;
};

struct PairMatchCounts {
  long long scene_pairs = 0;  ///< nC2
  long long far_pairs = 0;    ///< skipped: farther apart than the model diameter (spatial consistency)
  long long comparisons = 0;  ///< (scene pairs within distance) × (ordered model pairs of the same types)
  long long votes = 0;
};

/// Votes of one model for every scene pair. Degenerate model pairs (directions within 0.15 rad
/// of parallel) cannot fix a rotation and give no vote. Repeated orientations from one scene pair
/// (symmetric model faces) count once.
std::vector<Vote> match_pairs(const ObjectModel& model, int model_index, const SceneFeatures& scene,
                              const RecognitionParams& params, PairMatchCounts& counts);

/// The rotation R with R·a_O ≈ a_C and R·b_O ≈ b_C (unit vectors, not parallel); the error in
/// the angle between the pairs is split evenly between the two.
Eigen::Matrix3d rotation_from_directions(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, const Eigen::Vector3d& a_C,
                                         const Eigen::Vector3d& b_C);

/// Angle (rad) of R_a^T R_b.
double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

/// min over S in symmetries of the angle between R_a and R_b·S (symmetries empty = identity only);
/// `best` receives the index of the minimizing S (0 when empty).
double symmetric_rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                                const std::vector<Eigen::Matrix3d>& symmetries, int* best = nullptr);

/// symmetric_rotation_angle()'s `best` alone, without the arccosine.
int closest_symmetry(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b, const std::vector<Eigen::Matrix3d>& symmetries);

/// Compares symmetric_rotation_angle() with a fixed bound, with the same answers: the cosine
/// of the bound is taken once, and the arccosine only when the trace lies within 1e-9 of it (the
/// hot loops of peak search and suppression compare thousands of rotations per frame).
class RotationAngleBound {
 public:
  explicit RotationAngleBound(double angle);
  /// symmetric_rotation_angle(R_a, R_b, symmetries) <= angle
  [[nodiscard]] bool at_most(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                             const std::vector<Eigen::Matrix3d>& symmetries) const;
  /// symmetric_rotation_angle(R_a, R_b, symmetries) < angle
  [[nodiscard]] bool below(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                           const std::vector<Eigen::Matrix3d>& symmetries) const;

 private:
  // -1: clearly beyond the bound, +1: clearly within it, 0: too close to tell without the angle.
  [[nodiscard]] int side(double half_trace_minus_one) const;
  double angle_, cos_;
};

/// The canonical representative R·S (S in symmetries) closest to the identity; `index` gets S's index.
Eigen::Matrix3d fold_symmetry(const Eigen::Matrix3d& R, const std::vector<Eigen::Matrix3d>& symmetries, int* index = nullptr);

/// Projects a 3x3 matrix to the nearest rotation (SVD).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M);

}  // namespace binpick::recognition
