// Near-symmetries of a model (a half turn that maps most of its surface onto itself, e.g. the
// casting turned about its plate normal) and the choice between a pose and its flipped twin.
#pragma once
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "verify.hpp"

#include <vector>

namespace binpick::recognition {

/// A half turn S (pose in the object frame O) under which most of the model surface lands on the
/// surface again; `distinct` lists the samples that do not (the parts that tell X and X·S apart).
struct NearSymmetry {
  Pose S_O = Pose::Identity();
  double symmetric_fraction = 0.0;  ///< of the samples, those S maps onto the surface
  SurfaceSamples distinct;          ///< samples S moves off the surface
};

/// Candidates are half turns about the three boundary-box axes through the box centre and through
/// the object origin; one is kept when at least `min_fraction` of `samples` map within `tol` m of
/// a `reference` sample (a denser sampling of the same model, spacing well below tol) and it is
/// not an exact symmetry (some samples move off). Deterministic.
std::vector<NearSymmetry> near_symmetries(const ObjectModel& model, const SurfaceSamples& samples,
                                          const SurfaceSamples& reference, double tol, double min_fraction);

/// Evidence for a pose on a near-symmetry's distinct samples: confirmed minus `through_weight`
/// times contradicted samples (only the parts that differ between X and X·S are compared).
double distinct_score(const NearSymmetry& s, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                      double inlier_tol, double through_margin, double through_weight);

}  // namespace binpick::recognition
