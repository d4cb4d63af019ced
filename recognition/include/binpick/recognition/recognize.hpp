// Pair-feature Hough recognition (paper §4–5): every scene feature pair against every ordered
// model pair, dot votes in a 3-D orientation Hough space, high peaks -> detected objects, low
// consistent peaks -> possible objects.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/features.hpp"

#include <array>
#include <cstddef>
#include <vector>

namespace binpick::recognition {

/// Per-frame statistics, as the paper reports them (§7, §8).
struct RecognitionStats {
  int planes = 0;  ///< features seen
  int cylinders = 0;
  long long scene_pairs = 0;              ///< nC2 over features used
  long long comparisons = 0;              ///< scene pairs × ordered model pairs
  long long votes = 0;                    ///< dot votes cast
  double votes_pct_of_pairs = 0.0;        ///< 100·votes / nC2
  double votes_pct_of_comparisons = 0.0;  ///< 100·votes / comparisons
  int peaks = 0;                          ///< local maxima with ≥ low_threshold votes
  int high_peaks = 0;
  int low_peaks = 0;
  int detected = 0;
  int possible = 0;
  std::size_t hough_bytes = 0;        ///< accumulator memory actually used (sparse), summed over models
  std::size_t hough_dense_bytes = 0;  ///< what a dense int32 accumulator would need, summed over models
  long long far_pairs = 0;            ///< scene pairs skipped as farther apart than the model (summed over models)
  int invalid_vote_lines = 0;         ///< votes whose position line was empty (patch cannot fit the face)
  int rejected_by_verify = 0;         ///< hypotheses (position clusters) the depth image contradicts
  int suppressed = 0;                 ///< duplicate detections removed (shared features)
  int face_poses = 0;                 ///< scene plane and model face pairs posed from the face alone (beyond the paper)
  int faces_held = 0;                 ///< scene planes not posed alone: they lie on a verified face pose's other faces
  int models_skipped = 0;             ///< models with fewer than two usable features
  double features_ms = 0.0, voting_ms = 0.0, peaks_ms = 0.0, positions_ms = 0.0, possible_ms = 0.0, refine_ms = 0.0,
         total_ms = 0.0;
};

/// One occupied Hough cell, for plots (Fig. 6 analogue): rotation-vector coordinates of the
/// cell centre (rad, in the model's symmetry-folded fundamental domain) and its vote count.
struct HoughCell {
  int model = 0;
  Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();
  int votes = 0;
  bool high = false;
};

struct RecognitionResult {
  std::vector<DetectedObject> detected;  ///< X_WO in the world frame of the camera given
  std::vector<PossibleObject> possible;
  RecognitionStats stats;
  SceneFeatures features;
  std::vector<HoughCell> hough;
};

/// Everything after feature extraction: pair matching, voting, peaks, positions, clustering,
/// possible objects, optional refinement (params.refine). Poses are returned in the world frame
/// (X_WO = camera.X_WC · X_CO). Used by recognize() and by tests on synthetic features.
/// Throws InputError for out-of-range parameters.
RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params);

/// The same with the depth image the features came from (nullptr = as above). With it and
/// params.verify, every hypothesis is checked against the image before duplicate suppression: one
/// whose camera-facing surface the sensor sees through is rejected, the rest are ranked by the
/// surface the image confirms, and one whose confirmed pixels a stronger one already explains is
/// a duplicate. The refined pose is kept when the image confirms it more than the voted one.
/// Beyond the paper, with the image only: low peaks of at least 3 votes and single whole faces
/// (face_poses.hpp) are tried as detections under a stricter verification, and a pose is replaced
/// by its half-turned twin (flips.hpp) when the image confirms the twin clearly more.
RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params, const DepthImage* depth);

/// Model-only verification data (surface samples, near-symmetries) is computed once per model
/// content and kept per thread (a few models; keyed by the mesh and box, compared exactly). Off,
/// every call recomputes it (the results are the same; for tests). Affects the calling thread only.
void set_model_cache_enabled(bool enabled);
/// Models held by the calling thread's cache.
std::size_t model_cache_entries();

/// Runs the whole pipeline. Models with fewer than two usable features are skipped (a warning
/// via the logger); an all-NaN image gives an empty result. Throws InputError when the image
/// size does not match the camera.
RecognitionResult recognize(const std::vector<ObjectModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params);

}  // namespace binpick::recognition
