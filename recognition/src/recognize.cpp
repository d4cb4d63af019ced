// recognize(): the stages after feature extraction in order, each in its own file (stages.hpp), over
// the compiled models and the frame's workspace; the result in the world frame.
#include "binpick/recognition/recognize.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/timing.hpp"
#include "stages.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

namespace binpick::recognition {

namespace {

void validate(const RecognitionParams& p) {
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  require_input(in(p.pair_angle_tol, 1e-4, 0.8),
                "recognition.pair_angle_tol: expected (0, 0.8] rad, got " + std::to_string(p.pair_angle_tol));
  require_input(in(p.size_tolerance, 1.0, 100.0),
                "recognition.size_tolerance: expected >= 1, got " + std::to_string(p.size_tolerance));
  require_input(in(p.max_pair_distance, 0.0, 1e3),
                "recognition.max_pair_distance: expected >= 0 m, got " + std::to_string(p.max_pair_distance));
  require_input(p.high_threshold >= 1, "recognition.high_threshold: expected >= 1, got " + std::to_string(p.high_threshold));
  require_input(p.low_threshold >= 1 && p.low_threshold <= p.high_threshold,
                "recognition.low_threshold: expected 1..high_threshold, got " + std::to_string(p.low_threshold));
  require_input(in(p.cluster_radius, 1e-5, 10.0),
                "recognition.cluster_radius: expected > 0 m, got " + std::to_string(p.cluster_radius));
  require_input(in(p.possible_interval, 1e-5, 10.0),
                "recognition.possible_interval: expected > 0 m, got " + std::to_string(p.possible_interval));
  require_input(in(p.conflict_tolerance, 1e-5, 10.0),
                "recognition.conflict_tolerance: expected > 0 m, got " + std::to_string(p.conflict_tolerance));
  require_input(in(p.single_face.turn_step, 1e-4, 10.0),
                "recognition.single_face.turn_step: expected > 0 rad, got " + std::to_string(p.single_face.turn_step));
  require_input(in(p.search.line_step, 1e-5, 10.0),
                "recognition.search.line_step: expected > 0 m, got " + std::to_string(p.search.line_step));
  require_input(p.point_pairs.reference_step >= 1 && p.point_pairs.low_threshold >= 1 &&
                    p.point_pairs.low_threshold <= p.point_pairs.high_threshold && in(p.point_pairs.cluster_fraction, 1e-3, 10.0),
                "recognition.point_pairs: expected reference_step >= 1, 1 <= low_threshold <= high_threshold, "
                "cluster_fraction > 0");
  require_input(p.verification.claim_cell_px >= 1,
                "recognition.verification.claim_cell_px: expected >= 1, got " + std::to_string(p.verification.claim_cell_px));
}

// The samples a model was compiled with must be those the frame's parameters ask for.
void check_compiled(const RecognitionModel& m, const RecognitionParams& p) {
  const detail::CompiledModel& c = m.compiled();
  const VerifyParams &a = c.verify_params, &b = p.verification;
  const PoseSearchParams &sa = c.search_params, &sb = p.search;
  require_input(c.verification && a.sample_spacing == b.sample_spacing && a.coarse_spacing == b.coarse_spacing &&
                    a.self_occlusion == b.self_occlusion && a.view_directions == b.view_directions &&
                    c.point_pairs_params.enabled == p.point_pairs.enabled &&
                    c.point_pairs_params.sampling == p.point_pairs.sampling &&
                    c.point_pairs_params.angle_bins == p.point_pairs.angle_bins && sa.reference_spacing == sb.reference_spacing &&
                    sa.symmetry_tolerance == sb.symmetry_tolerance && sa.min_near_symmetry == sb.min_near_symmetry,
                "recognition: model '" + c.object.name +
                    "' was compiled with other verification parameters than the frame's (compile it with the same "
                    "recognition parameters)");
}

// Detected objects and possible objects in the world frame.
void write_result(const Camera& camera, const std::vector<detail::Hypothesis>& accepted,
                  const std::vector<detail::Hypothesis>& possible, RecognitionResult& result) {
  for (const auto& h : accepted) {
    DetectedObject d;
    d.model = h.model;
    d.X_WO = camera.X_WC * h.X_CO;
    d.peak_votes = h.peak_votes;
    d.support = h.support;
    // Not calibrated: the covered fraction of the predicted visible surface times a support term.
    d.score = h.explained.fit * static_cast<double>(h.support) / (h.support + 2.0);
    result.detected.push_back(d);
  }
  for (const auto& h : possible) {
    PossibleObject p;
    p.model = h.model;
    p.peak_votes = h.peak_votes;
    for (const auto& t : h.positions) {
      Pose X_CO = h.X_CO;
      X_CO.translation() = t;
      p.X_WO_representatives.push_back(camera.X_WC * X_CO);
    }
    result.possible.push_back(std::move(p));
  }
}

RecognitionResult run_stages(const std::vector<RecognitionModel>& models, const SceneFeatures& features, const Camera& camera,
                             const RecognitionParams& params, RecognitionWorkspace& workspace, const DepthImage* depth,
                             std::vector<detail::StageTrace>* trace = nullptr) {
  using namespace detail;
  validate(params);
  const auto t_total = SteadyClock::now();
  RecognitionResult result;
  RecognitionStats& st = result.stats;
  st.planes = static_cast<int>(features.planes.size());
  st.cylinders = params.cylinders ? static_cast<int>(features.cylinders.size()) : 0;
  const long long n = st.planes + st.cylinders;
  st.scene_pairs = n * (n - 1) / 2;
  for (const auto& m : models) require_input(!m.empty(), "recognition: an empty RecognitionModel (not compiled)");
  const bool use_depth = depth != nullptr && params.verify;
  if (use_depth)
    for (const auto& m : models) check_compiled(m, params);
  WorkspaceData& ws = workspace.data();
  ws.fine_memo.clear();
  ws.coarse_memo.clear();
  std::optional<DepthScorer> scorer;
  if (use_depth) scorer.emplace(models, *depth, camera.intrinsics, params.verification, ws);
  Frame f{models,
          features,
          camera,
          params,
          use_depth ? depth : nullptr,
          use_depth ? &*scorer : nullptr,
          std::max(0.003, 0.5 * params.cluster_radius),
          st,
          trace};

  std::vector<Hypothesis> detected, possible;
  for (std::size_t mi = 0; mi < models.size(); ++mi) {
    const ObjectModel& model = models[mi].object();
    const bool pairs = usable_feature_count(model) >= 2;
    if (!pairs && models[mi].compiled().point_pairs.empty()) {
      spdlog::warn("recognition: model '{}' has {} usable features (need 2); skipped", model.name, usable_feature_count(model));
      ++st.models_skipped;
      continue;
    }
    if (pairs) pair_hypotheses(f, static_cast<int>(mi), detected, possible, result.hough);
    if (use_depth && params.single_face.enabled) face_hypotheses(f, static_cast<int>(mi), detected);
    if (use_depth) point_pair_hypotheses(f, static_cast<int>(mi), detected, possible, result.hough);
  }
  f.record("candidates", detected);
  auto t0 = SteadyClock::now();
  refine_hypotheses(f, detected);
  f.record("refined", detected);
  choose_twins(f, detected);
  f.record("twins", detected);
  st.refine_ms = ms_since(t0);
  t0 = SteadyClock::now();
  verify_hypotheses(f, detected);
  f.record("verified", detected);
  st.refine_ms += ms_since(t0);
  t0 = SteadyClock::now();
  std::vector<SceneRef> explained;
  const std::vector<Hypothesis> accepted = suppress_duplicates(f, std::move(detected), explained, ws);
  f.record("accepted", accepted);
  st.positions_ms += ms_since(t0);
  t0 = SteadyClock::now();
  const std::vector<Hypothesis> kept_possible = filter_possible(f, std::move(possible), accepted, explained);
  f.record("possible", kept_possible);
  st.possible_ms += ms_since(t0);

  write_result(camera, accepted, kept_possible, result);
  st.detected = static_cast<int>(result.detected.size());
  st.possible = static_cast<int>(result.possible.size());
  st.votes_pct_of_pairs = st.scene_pairs > 0 ? 100.0 * st.votes / st.scene_pairs : 0.0;
  st.votes_pct_of_comparisons = st.comparisons > 0 ? 100.0 * st.votes / st.comparisons : 0.0;
  st.features_ms = features.normals_ms + features.regions_ms;
  st.total_ms = ms_since(t_total);
  return result;
}

}  // namespace

RecognitionResult recognize_features(const std::vector<RecognitionModel>& models, const SceneFeatures& features,
                                     const Camera& camera, const RecognitionParams& params, RecognitionWorkspace& workspace,
                                     const DepthImage* depth) {
  return run_stages(models, features, camera, params, workspace, depth);
}

namespace {

RecognitionResult recognize_image(const std::vector<RecognitionModel>& models, const DepthImage& depth, const Camera& camera,
                                  const RecognitionParams& params, RecognitionWorkspace& workspace,
                                  std::vector<detail::StageTrace>* trace) {
  camera.intrinsics.validate("camera");
  require_input(depth.width == camera.intrinsics.width && depth.height == camera.intrinsics.height &&
                    depth.depth.size() == static_cast<std::size_t>(depth.width) * depth.height,
                "depth image: expected " + std::to_string(camera.intrinsics.width) + "x" +
                    std::to_string(camera.intrinsics.height) + " (the camera's size), got " + std::to_string(depth.width) + "x" +
                    std::to_string(depth.height));
  const auto t0 = SteadyClock::now();
  const bool point_pairs = std::any_of(models.begin(), models.end(),
                                       [](const RecognitionModel& m) { return !m.empty() && !m.compiled().point_pairs.empty(); });
  SceneFeatures features = extract_features(depth, camera.intrinsics, params, point_pairs && params.verify);
  const double features_ms = ms_since(t0);
  RecognitionResult result = run_stages(models, features, camera, params, workspace, &depth, trace);
  result.features = std::move(features);  // a per-pixel map: a copy would cost a frame's page faults
  result.stats.features_ms = features_ms;
  result.stats.total_ms += features_ms;
  return result;
}

}  // namespace

RecognitionResult recognize(const std::vector<RecognitionModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params, RecognitionWorkspace& workspace) {
  return recognize_image(models, depth, camera, params, workspace, nullptr);
}

RecognitionResult detail::recognize_traced(const std::vector<RecognitionModel>& models, const DepthImage& depth,
                                           const Camera& camera, const RecognitionParams& params, RecognitionWorkspace& workspace,
                                           std::vector<StageTrace>& trace) {
  return recognize_image(models, depth, camera, params, workspace, &trace);
}

RecognitionResult recognize(const std::vector<ObjectModel>& models, const DepthImage& depth, const Camera& camera,
                            const RecognitionParams& params) {
  RecognitionWorkspace workspace;
  return recognize(compile(models, params), depth, camera, params, workspace);
}

RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params, const DepthImage* depth) {
  RecognitionParams compile_params = params;
  compile_params.verify = params.verify && depth != nullptr;  // no image: nothing to verify against
  RecognitionWorkspace workspace;
  return recognize_features(compile(models, compile_params), features, camera, params, workspace, depth);
}

}  // namespace binpick::recognition
