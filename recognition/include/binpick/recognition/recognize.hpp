// Pair-feature Hough recognition (paper §4–5): every scene feature pair against every ordered
// model pair, dot votes in a 3-D orientation Hough space, high peaks -> detected objects, low
// consistent peaks -> possible objects.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"
#include "binpick/core/recognition_params.hpp"
#include "binpick/recognition/features.hpp"

#include <array>
#include <cstddef>
#include <memory>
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
  long long point_pair_votes = 0;     ///< reference points whose point pairs agreed on a pose (dot votes)
  double features_ms = 0.0, voting_ms = 0.0, peaks_ms = 0.0, positions_ms = 0.0, possible_ms = 0.0, refine_ms = 0.0,
         point_pairs_ms = 0.0, total_ms = 0.0;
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

namespace detail {
struct CompiledModel;
struct WorkspaceData;
}  // namespace detail

/// An object model compiled for recognition (MuJoCo's const mjModel): everything that depends only
/// on the part and the parameters (the model's surface samples for depth verification, its
/// near-symmetries and their distinct samples), computed once and shared read-only by every frame
/// and thread. Copies share the same data. Default-constructed = empty (recognize() rejects it).
class RecognitionModel {
 public:
  RecognitionModel() = default;
  /// The model it was compiled from.
  [[nodiscard]] const ObjectModel& object() const;
  [[nodiscard]] bool empty() const { return data_ == nullptr; }
  /// Internal to recognition (the stages read it).
  [[nodiscard]] const detail::CompiledModel& compiled() const { return *data_; }

 private:
  friend RecognitionModel compile(const ObjectModel& model, const RecognitionParams& params);
  std::shared_ptr<const detail::CompiledModel> data_;
};

/// Compiles one model for frames recognized with `params` (only params.verification and
/// params.search's symmetry keys enter; a frame with other values there is an InputError).
/// Throws InputError for out-of-range parameters.
RecognitionModel compile(const ObjectModel& model, const RecognitionParams& params);
/// Compiles each model in order.
std::vector<RecognitionModel> compile(const std::vector<ObjectModel>& models, const RecognitionParams& params);

/// Per-frame scratch of recognize() (MuJoCo's mjData): the memo tables of depth scores and the claim
/// grid of duplicate suppression, kept between frames so that their memory is reused. One per thread
/// (not thread-safe); it carries nothing from one frame into the next.
class RecognitionWorkspace {
 public:
  RecognitionWorkspace();
  ~RecognitionWorkspace();
  RecognitionWorkspace(RecognitionWorkspace&&) noexcept;
  RecognitionWorkspace& operator=(RecognitionWorkspace&&) noexcept;
  RecognitionWorkspace(const RecognitionWorkspace&) = delete;
  RecognitionWorkspace& operator=(const RecognitionWorkspace&) = delete;
  [[nodiscard]] detail::WorkspaceData& data() { return *data_; }

 private:
  std::unique_ptr<detail::WorkspaceData> data_;
};

/// Runs the whole pipeline on a depth image: features, pair votes, peaks, positions, single-face
/// poses, refinement, verification against the image, duplicate suppression, possible objects.
/// Models with fewer than two usable features cast no pair votes (a warning via the logger). An
/// all-NaN image gives an empty result. Poses are in the world frame (X_WO = camera.X_WC · X_CO).
/// Throws InputError when the image size does not match the camera, for out-of-range parameters,
/// or for a model compiled with other verification parameters.
RecognitionResult recognize(const std::vector<RecognitionModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params, RecognitionWorkspace& workspace);

/// Everything after feature extraction, on given features (tests and benchmarks on synthetic
/// features). With the depth image the features came from and params.verify, every hypothesis is
/// checked against it before duplicate suppression: one whose camera-facing surface the sensor sees
/// through is rejected, the rest are ranked by the surface the image confirms, and one whose
/// confirmed pixels a stronger one already explains is a duplicate. Beyond the paper, with the
/// image only: low peaks of a few votes and single whole faces are tried as detections under a
/// stricter verification, and a pose is replaced by its half-turned twin when the image confirms the
/// twin clearly more. Without the image (nullptr) the paper's method alone. result.features is left
/// empty (the caller has them).
RecognitionResult recognize_features(const std::vector<RecognitionModel>& models, const SceneFeatures& features,
                                     const Camera& camera, const RecognitionParams& params, RecognitionWorkspace& workspace,
                                     const DepthImage* depth = nullptr);

/// One-shot forms for a single frame (a command on one image, tests): compile the models for this
/// call alone. A loop over frames compiles once and keeps a workspace instead.
RecognitionResult recognize(const std::vector<ObjectModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params);
RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params, const DepthImage* depth = nullptr);

}  // namespace binpick::recognition
