// Point-pair votes (Drost et al. 2010, with Vidal et al. 2018's scene sampling): for parts that pairs
// of planes and cylinders cannot pose (rotational caps, freeform or rounded parts, plates), pairs of
// oriented surface points fix the whole pose. Each scene reference point's best pose is one dot vote
// in the same orientation Hough space as the paper's pair votes, with its position attached.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/recognition/features.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace binpick::recognition {

/// A model's point-pair table: its surface points at `step` m with outward normals, and every
/// ordered pair of them within `max_distance` hashed by its quantized feature (distance, the two
/// normals' angles to the joining line, the angle between the normals).
struct PointPairModel {
  double step = 0.0;
  double max_distance = 0.0;
  int angle_bins = 0;  ///< over [0, pi] for each of the feature's three angles
  int alpha_bins = 0;  ///< over [0, 2 pi) for the turn about the reference normal
  int distance_bins = 0;
  std::vector<Eigen::Vector3f> p_O, n_O;
  std::vector<Eigen::Matrix3f> R_gO;   ///< per point: the rotation taking its normal to +x
  std::vector<std::uint32_t> begin;    ///< per feature key, the first entry (size = keys + 1)
  std::vector<std::uint32_t> entries;  ///< (point index << 8) | alpha bin of the pair's second point
  [[nodiscard]] bool empty() const { return p_O.empty(); }
};

/// Builds the table: points spread over the mesh `step` m apart (at most one per step-sized voxel).
/// Throws InputError unless step > 0 and 4 <= angle_bins <= 64.
PointPairModel make_point_pair_model(const ObjectModel& model, double step, int angle_bins);

/// Oriented scene points `step` m apart (one per voxel) from the features' cloud, leaving out points
/// on planes larger than any model could show (both rectangle sides beyond `background_extent` m:
/// the bin's floor and walls).
struct ScenePoints {
  std::vector<Eigen::Vector3f> p_C, n_C;
};
ScenePoints sample_scene_points(const SceneFeatures& features, double step, double background_extent);

/// One reference point's best pose: X_CO and the votes of the table entries that agreed on it.
struct PointPairPose {
  Pose X_CO = Pose::Identity();
  int votes = 0;
  int reference = -1;  ///< index into the scene points
};

/// Every `reference_step`-th scene point is a reference: each pairs with the scene points within
/// the model's reach, looks its features up and votes for (model point, turn); the best of each
/// reference is its pose (when at least `min_votes` agree). Deterministic.
std::vector<PointPairPose> vote_point_pairs(const PointPairModel& model, const ScenePoints& scene, int reference_step,
                                            int min_votes);

}  // namespace binpick::recognition
