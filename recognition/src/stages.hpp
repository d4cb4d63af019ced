// The stages of recognition after feature extraction (DESIGN.md §6) as free functions over one
// frame (compiled models, features, camera, image, parameters) and its workspace; recognize.cpp
// runs them in order: pair votes -> single faces -> refinement -> twins -> verification ->
// suppression -> possible objects.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/recognition_params.hpp"
#include "binpick/recognition/features.hpp"
#include "binpick/recognition/recognize.hpp"
#include "flips.hpp"
#include "pairs.hpp"
#include "point_pairs.hpp"
#include "positions.hpp"
#include "verify.hpp"
#include "visibility.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace binpick::recognition::detail {

/// What a model compiles to (RecognitionModel): the object and the samples depth verification
/// reads, with the parameters they were made with.
struct CompiledModel {
  ObjectModel object;
  bool verification = false;  ///< fine, coarse and flips computed (params.verify)
  SurfaceSamples fine;        ///< verify and rank
  SurfaceSamples coarse;      ///< place along lines, search, gate
  /// With verification.self_occlusion: fine and coarse per view direction, self-hidden ones left out.
  ViewSamples fine_views, coarse_views;
  PointPairModel point_pairs;                               ///< the point-pair table, when params.point_pairs.enabled
  Eigen::Vector3d view_centre_O = Eigen::Vector3d::Zero();  ///< the point view directions are taken from
  std::vector<NearSymmetry> flips;
  VerifyParams verify_params;
  PoseSearchParams search_params;
  PointPairParams point_pairs_params;
};

/// A model and the exact bits of a pose: equal keys give equal depth_support, so repeated
/// evaluations are looked up.
struct PoseKey {
  int model = 0;
  double X[12] = {};
  PoseKey(int m, const Pose& X_CO);
  bool operator==(const PoseKey& o) const { return model == o.model && std::memcmp(X, o.X, sizeof(X)) == 0; }
};
struct PoseKeyHash {
  std::size_t operator()(const PoseKey& k) const;
};
using SupportMemo = std::unordered_map<PoseKey, DepthSupport, PoseKeyHash>;

/// RecognitionWorkspace's contents: cleared at the start of every frame, their memory kept.
struct WorkspaceData {
  SupportMemo fine_memo, coarse_memo;
  std::vector<char> claimed;             ///< claim grid of duplicate suppression
  std::vector<std::uint64_t> cell_bits;  ///< sorted_cells()' bitmap over the grid
};

/// How well a pose explains the scene patches (explain()).
struct Explanation {
  int planes = 0;
  double fit = 0.0;
};

/// A pose hypothesis on its way through the stages.
struct Hypothesis {
  int model = 0;
  Pose X_CO = Pose::Identity();
  int peak_votes = 0;
  int support = 0;
  Explanation explained;
  double score = 0.0;              ///< depth samples the image confirms minus weighted contradictions (0 without an image)
  double rival_score = 0.0;        ///< twin_score() at verification: what decides between rival poses of one object
  std::vector<SceneRef> features;  ///< distinct scene features of the supporting votes
  std::vector<Eigen::Vector3d> positions;  ///< possible objects: representatives (t of X_CO)
  bool low = false;                        ///< from a low peak: a detection only when the image confirms it strictly
  int face_plane = -1;                     ///< posed from this one whole scene plane (face_hypotheses), else -1
};

/// Depth scores of poses against the frame's image, memoized in the workspace.
class DepthScorer {
 public:
  DepthScorer(const std::vector<RecognitionModel>& models, const DepthImage& depth, const CameraIntrinsics& intrinsics,
              const VerifyParams& params, WorkspaceData& workspace);
  /// The fine samples the camera can see at h's pose (all of them without self-occlusion), and their
  /// support with the confirmed pixels (verification and the rivalry read them).
  [[nodiscard]] const SurfaceSamples& fine_samples(const Hypothesis& h) const;
  const DepthSupport& fine(const Hypothesis& h);
  /// Likewise the coarse samples.
  [[nodiscard]] const SurfaceSamples& coarse_samples(const Hypothesis& h) const;
  const DepthSupport& coarse(const Hypothesis& h);
  /// A subset of some coarse samples (samples_for_search), not memoized.
  [[nodiscard]] DepthSupport search(const SurfaceSamples& samples, const Pose& X_CO) const;
  /// A search's score over a subset of `base` is that of all of `base` (samples_for_search): kept as
  /// h's coarse score when `base` is what coarse() reads at h's pose.
  void remember_coarse(const Hypothesis& h, const DepthSupport& s, const SurfaceSamples& base);
  /// Clearly contradicted: dropped before refinement and fine verification.
  [[nodiscard]] bool clearly_wrong(const DepthSupport& s) const;
  /// Confirmed samples minus weighted contradictions.
  [[nodiscard]] double depth_score(const DepthSupport& s) const { return s.inliers - params_.through_weight * s.through; }
  /// Between poses of one object: depth_score() minus the samples the seen surface hides.
  [[nodiscard]] double twin_score(const DepthSupport& s) const {
    return depth_score(s) - params_.hidden_weight * (s.measured - s.inliers - s.through);
  }
  /// distinct_score() of a near-symmetry at a pose.
  [[nodiscard]] double distinct(const NearSymmetry& f, const Pose& X_CO) const;
  [[nodiscard]] const VerifyParams& params() const { return params_; }

 private:
  const std::vector<RecognitionModel>& models_;
  const DepthImage& depth_;
  const CameraIntrinsics& intrinsics_;
  const VerifyParams& params_;
  WorkspaceData& ws_;
};

/// The hypotheses after one stage, for developers' tools (bench/recognition/trace_frame.cpp).
struct StageTrace {
  const char* stage = "";
  std::vector<Hypothesis> hypotheses;
};

/// One frame as the stages see it.
struct Frame {
  const std::vector<RecognitionModel>& models;
  const SceneFeatures& features;
  const Camera& camera;
  const RecognitionParams& params;
  const DepthImage* depth;  ///< the image to verify against, null for the paper's method alone
  DepthScorer* scorer;      ///< non-null exactly when depth is
  double slack;             ///< m a patch may exceed its face's rectangle (positions, explain())
  RecognitionStats& stats;
  std::vector<StageTrace>* trace = nullptr;  ///< when set, every stage's output is appended
  void record(const char* stage, const std::vector<Hypothesis>& h) const {
    if (trace) trace->push_back({stage, h});
  }
  /// Appends one hypothesis to the stage's entry (made when the last entry is another stage's).
  void record_one(const char* stage, const Hypothesis& h) const {
    if (!trace) return;
    if (trace->empty() || std::string_view(trace->back().stage) != stage) trace->push_back({stage, {}});
    trace->back().hypotheses.push_back(h);
  }
  [[nodiscard]] const ObjectModel& object(int m) const { return models[m].object(); }
  [[nodiscard]] const CompiledModel& compiled(int m) const { return models[m].compiled(); }
  [[nodiscard]] bool use_depth() const { return depth != nullptr; }
};

/// recognize() with every stage's hypotheses appended to `trace` (developers' tools).
RecognitionResult recognize_traced(const std::vector<RecognitionModel>& models, const DepthImage& depth, const Camera& camera,
                                   const RecognitionParams& params, RecognitionWorkspace& workspace,
                                   std::vector<StageTrace>& trace);

// hypothesis.cpp
/// The scene planes that lie on a model face under X_CO (normal, offset and centre inside the face
/// rectangle) and the fraction of the model area predicted to face the camera that they cover.
/// `held`, when given, gets per scene plane whether it lies on a face.
Explanation explain(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO, const RecognitionParams& p,
                    double slack, std::vector<char>* held = nullptr);
/// Distinct scene features of some votes.
std::vector<SceneRef> features_of(const std::vector<int>& vote_ids, const std::vector<Vote>& votes);
/// Fraction of `a` found in `b` (1 for empty a).
double overlap_fraction(const std::vector<SceneRef>& a, const std::vector<SceneRef>& b);

// pair_stage.cpp
/// Pair votes of model m -> Hough space -> peaks -> position clusters -> hypotheses: the clusters of
/// high peaks (and, with the image, of low peaks of at least low_peaks.min_votes) as candidate
/// detections, consistent low peaks as possible objects. Appends the model's occupied Hough cells.
void pair_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected, std::vector<Hypothesis>& possible,
                     std::vector<HoughCell>& cells);
// line_search.cpp
/// Where along a cluster's free line the image confirms most surface (coarse to fine).
Eigen::Vector3d place_on_line(Frame& f, const Hypothesis& h, const PositionCluster& c);

// point_pair_stage.cpp
/// Point-pair votes of model m -> Hough space -> peaks -> position clusters, refined onto the image:
/// candidate detections (high peaks, and low ones of at least low_peaks.min_votes) and possible
/// objects (low peaks). With the image only.
void point_pair_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected, std::vector<Hypothesis>& possible,
                           std::vector<HoughCell>& cells);

// face_stage.cpp
/// Poses from single whole scene planes of model m's large faces (with the image only).
void face_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected);
// face_search.cpp
/// X0 turned by `a` rad about the plane's normal through its rectangle centre.
Pose turn_face(const Pose& X0, const ScenePlane& sp, double a);
/// Turns h about the face normal to the best coarse score; returns it (`untouched` = h's as it comes).
/// `samples` = samples_for_search() of `base`, the coarse samples seen at h's pose as it comes.
double find_face_turn(Frame& f, Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples, const SurfaceSamples& base,
                      double untouched);
/// Settles h's turn and shift on the coarse samples; returns the fine score (`start` = h's coarse one).
double settle_face(Frame& f, Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples, const SurfaceSamples& base,
                   double start);

// refine_stage.cpp
/// Explains every hypothesis and refines it onto the patches (params.refine), keeping the refined
/// pose when the image (or, without one, the patches) favour it.
void refine_hypotheses(Frame& f, std::vector<Hypothesis>& detected);
/// Replaces a pose by a half-turned twin the image confirms clearly more (with the image only).
void choose_twins(Frame& f, std::vector<Hypothesis>& detected);

// verify_stage.cpp
/// Drops the hypotheses the image contradicts or does not confirm enough; scores the rest.
void verify_hypotheses(Frame& f, std::vector<Hypothesis>& detected);

// suppress_stage.cpp
/// Strongest first, drops rivals and duplicates (shared pixels, features or pose); returns the
/// accepted detections and adds their scene features to `explained`.
std::vector<Hypothesis> suppress_duplicates(Frame& f, std::vector<Hypothesis> detected, std::vector<SceneRef>& explained,
                                            WorkspaceData& ws);

// possible_stage.cpp
/// The possible objects that remain: not explained by detections, not contradicted by the image,
/// not at a detection's pose, not repeated.
std::vector<Hypothesis> filter_possible(Frame& f, std::vector<Hypothesis> possible, const std::vector<Hypothesis>& accepted,
                                        const std::vector<SceneRef>& explained);

}  // namespace binpick::recognition::detail
