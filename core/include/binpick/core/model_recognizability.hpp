// How well recognition's votes can pose an object model: the features a range finder's patches can
// match, the feature pairs by the degrees of freedom they fix, and a warning when no vote poses it.
#pragma once

#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace binpick {

/// What recognition can match, in model terms. The defaults follow recognition's defaults.
struct RecognizabilityParams {
  /// m²: a smaller feature cannot be matched. Recognition keeps scene planes of at least
  /// recognition.min_plane_area (2 cm²), and a patch must fit inside its model face.
  double min_area = 2e-4;
  /// rad: directions closer than this to parallel or antiparallel leave the turn about them free;
  /// pair voting skips such pairs (its smallest pair angle, recognition/src/voting.cpp).
  double min_pair_angle = 0.15;
  /// m: parallel cylinder axes closer than this are one axis (coaxial).
  double coaxial_distance = 1e-3;
};

/// One class of unordered feature pairs: their types, whether their directions (plane normals,
/// cylinder axes) are parallel, and the degrees of freedom of the object's pose such a pair fixes.
struct PairClass {
  FeatureType first = FeatureType::kPlane;  ///< kPlane before kCylinder
  FeatureType second = FeatureType::kPlane;
  bool parallel = false;  ///< directions within min_pair_angle of parallel or antiparallel
  /// Rotational DOF: 3 = the orientation (up to a finite set); 2 = all but the turn about the
  /// common direction (parallel planes, a plane on a cylinder's axis, coaxial cylinders).
  int rotations = 0;
  /// Translational DOF: the rank of the position constraints (a plane fixes the position along
  /// its normal, a cylinder across its axis).
  int translations = 0;
  /// The free turn of a 2-rotation pair is about the part's revolution axis: a symmetry, so the
  /// pair fixes the orientation up to that symmetry.
  bool about_revolution_axis = false;
  bool voted = false;  ///< a vote path of recognition uses pairs of this class
  int count = 0;
  /// "plane-plane, non-parallel", "plane-cylinder, parallel", "cylinder-cylinder, coaxial", ...
  [[nodiscard]] std::string name() const;
  /// Fixes the orientation, up to the part's symmetries.
  [[nodiscard]] bool fixes_orientation() const { return rotations == 3 || about_revolution_axis; }
};

struct Recognizability {
  int usable_planes = 0;  ///< not ignored and at least min_area
  int usable_cylinders = 0;
  int small_features = 0;    ///< not ignored, smaller than min_area
  int ignored_features = 0;  ///< ignored by the model file
  long long pairs = 0;       ///< unordered pairs of usable features
  /// Classes with at least one pair: voted first, then by the DOF they fix, most first.
  std::vector<PairClass> pair_classes;
  long long posing_pairs = 0;                                  ///< pairs of voted classes that fix the orientation
  int translations = 0;                                        ///< translational DOF all usable features fix together
  Eigen::Vector3d free_direction_O = Eigen::Vector3d::Zero();  ///< along it no feature fixes the position (translations < 3)
  /// One line each, naming the model; empty when votes can pose the part.
  std::vector<std::string> warnings;
  [[nodiscard]] bool poseable() const { return posing_pairs > 0 && translations == 3; }
};

/// Classifies every unordered pair of usable features of `model` (ignore flags respected) and
/// says whether recognition's vote paths can pose it. Today's only path is the paper's pair
/// votes, which take pairs of non-parallel directions; a new vote path marks the classes it uses
/// (voted_by_recognition in model_recognizability.cpp) and the analysis follows.
Recognizability recognizability(const ObjectModel& model, const RecognizabilityParams& params = {});

}  // namespace binpick
