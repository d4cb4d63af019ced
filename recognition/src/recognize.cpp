// The recognition pipeline after feature extraction: votes -> peaks -> positions -> detected and
// possible objects, with duplicate suppression and optional refinement.
#include "binpick/recognition/recognize.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/hash.hpp"
#include "binpick/recognition/face_poses.hpp"
#include "binpick/recognition/flips.hpp"
#include "binpick/recognition/hough.hpp"
#include "binpick/recognition/pairs.hpp"
#include "binpick/recognition/positions.hpp"
#include "binpick/recognition/possible.hpp"
#include "binpick/recognition/refine.hpp"
#include "binpick/recognition/rivals.hpp"
#include "binpick/recognition/search_samples.hpp"
#include "binpick/recognition/verify.hpp"
#include "recognize_detail.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>

namespace binpick::recognition {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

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
}

struct Explanation {
  int planes = 0;
  double fit = 0.0;
};

struct Hypothesis {
  int model = 0;
  Pose X_CO = Pose::Identity();
  int peak_votes = 0;
  int support = 0;
  Explanation explained;
  double score = 0.0;                      // depth samples the image confirms minus weighted contradictions (0 without an image)
  double rival_score = 0.0;                // twin_score() at verification: what decides between rival poses of one object
  std::vector<SceneRef> features;          // distinct scene features of the supporting votes
  std::vector<Eigen::Vector3d> positions;  // possible objects: representatives (t of X_CO)
  bool low = false;                        // from a low peak: a detection only when the image confirms it strictly
  int face_plane = -1;                     // posed from this one whole scene plane (face_poses), else -1
};

std::vector<SceneRef> features_of(const std::vector<int>& vote_ids, const std::vector<Vote>& votes) {
  std::vector<SceneRef> out;
  for (int v : vote_ids)
    for (const auto& s : votes[v].scene)
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  return out;
}

double overlap_fraction(const std::vector<SceneRef>& a, const std::vector<SceneRef>& b) {
  if (a.empty()) return 1.0;
  int n = 0;
  for (const auto& x : a)
    if (std::find(b.begin(), b.end(), x) != b.end()) ++n;
  return static_cast<double>(n) / a.size();
}

// How well a pose explains the scene: the scene planes that lie on a model face under it
// (normal, offset and centre inside the face rectangle), and the fraction of the model area
// predicted to face the camera that those planes cover. Used to order competing hypotheses made
// of the same patches (e.g. a half-turn that maps the seen faces onto faces of equal offsets).
// `held`, when given, gets per scene plane whether it lies on a face.

Explanation explain(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO, const RecognitionParams& p,
                    double slack, std::vector<char>* held = nullptr) {
  Explanation e;
  if (held) held->assign(scene.planes.size(), 0);
  const Eigen::Matrix3d R = X_CO.linear();
  double predicted = 0.0, seen = 0.0;
  std::vector<double> seen_per_face(model.planes.size(), 0.0);
  // Per face and per call, not per scene plane (the same values: explain() runs for every
  // hypothesis against every patch of the frame).
  std::vector<Eigen::Vector3d> n_C(model.planes.size());
  for (std::size_t f = 0; f < model.planes.size(); ++f) {
    const auto& mp = model.planes[f];
    n_C[f] = R * mp.normal_O;
    if (mp.ignore) continue;
    if (n_C[f].dot(X_CO * mp.centroid_O) < 0.0) predicted += mp.area;
  }
  const double cos_tol = std::cos(p.pair_angle_tol);
  const Pose X_OC = X_CO.inverse();
  for (std::size_t k = 0; k < scene.planes.size(); ++k) {
    const ScenePlane& sp = scene.planes[k];
    const Eigen::Vector3d c_O = X_OC * sp.rect_center_C;
    const Eigen::Vector3d n_s = sp.normal_C.normalized();
    for (std::size_t f = 0; f < model.planes.size(); ++f) {
      const auto& mp = model.planes[f];
      if (mp.ignore || n_C[f].dot(n_s) < cos_tol) continue;
      if (std::abs(mp.normal_O.dot(c_O) - mp.offset) > p.conflict_tolerance) continue;
      const Eigen::Vector3d q = c_O - mp.rect_center_O;
      if (std::abs(q.dot(mp.rect_axis_u_O)) > mp.rect_half_u + slack ||
          std::abs(q.dot(mp.rect_axis_v_O)) > mp.rect_half_v + slack)
        continue;
      ++e.planes;
      seen_per_face[f] = std::min(mp.area, seen_per_face[f] + sp.area);
      if (held) (*held)[k] = 1;
      break;
    }
  }
  for (double a : seen_per_face) seen += a;
  e.fit = predicted > 0.0 ? std::min(1.0, seen / predicted) : 0.0;
  return e;
}

// Depth verification (beyond the paper). Measured on rendered heaps and the paper's layout.
constexpr double kSampleSpacing = 0.004;     // m between surface samples
constexpr double kCoarseSpacing = 0.008;     // m, for placing along lines and gating
constexpr double kInlierTolerance = 0.004;   // m: a sample the image confirms
constexpr double kSeeThroughMargin = 0.005;  // m: measured farther than the model by more than this
constexpr double kMaxSeeThrough = 0.05;      // fraction of measured samples
constexpr int kMinVerifySamples = 20;
constexpr double kMaxPossibleSeeThrough = 0.5;  // possible objects: only clearly contradicted positions go
// Of the samples facing the camera: explains enough of its surface (0.35 left partly covered
// castings on light-section heaps just short; 0.3 measured over 20 seeds keeps precision).
constexpr double kMinInlierFraction = 0.3;
constexpr double kMinFreeInlierFraction = 0.5;  // of a hypothesis' confirmed pixels not taken by a stronger one
constexpr int kMinInliers = 10;
// Low peaks tried as detections (measured on 20-seed heaps: 3 votes, these bounds keep precision).
constexpr int kMinVerifiedLowPeak = 3;
constexpr double kMaxLowSeeThrough = 0.03;
constexpr double kMinLowInlierFraction = 0.35;
constexpr double kMinLowMeasuredInliers = 0.6;  // of the measured samples, when shadows hide many
constexpr double kMinLowFacingInliers = 0.2;
constexpr double kFaceNudge = 0.001;          // m: fine shifts of a face pose at verification (then halved)
constexpr double kMaxFaceNudgeThrough = 2.0;  // of the see-through bound: only near misses are settled
// A single face seen whole: each rectangle side at least this of the model's. Faces seen whole
// measure 0.97-1.0 a side on the §7 layout; at 0.8 and 0.85 a smaller face also passed for a larger
// one of like shape (the block's two ends and its two long sides differ by 10-20 % a side), and such
// poses, half-turned, were false detections on 2 of 20 paper seeds (bench/recognition/heap_recall.py).
constexpr double kFaceMinFill = 0.9;
constexpr double kFaceSlack = 0.004;        // m a scene rectangle side may exceed the model's
constexpr double kMinFaceShare = 0.3;       // of the largest face's area: faces large enough to pose from alone
constexpr double kFaceMargin = 8.0;         // fine depth score the best turn of a face must lead the others by
constexpr double kMaxFaceTurn = 0.16;       // rad: turns of a single face about its normal tried either way
constexpr double kFaceTurnStep = 0.04;      // rad between them (then halved twice around the best)
constexpr double kFaceShift = 0.002;        // m: shifts in the face's plane tried (then halved once)
constexpr double kSamePoseDistance = 1e-6;  // m and rad: two poses equal up to rounding
constexpr double kSamePoseAngle = 1e-6;
constexpr double kTwinMargin = 5.0;  // coarse depth score a half-turned twin must gain to replace a pose
constexpr double kLineStep = 0.006;  // m between positions tried along a free line
constexpr int kMaxLineSteps = 24;
constexpr int kClaimCell = 5;          // px: about the sample spacing at the working distance
constexpr double kRivalOverlap = 0.5;  // of the smaller pose's confirmed cells, shared with a rival

constexpr double kReferenceSpacing = 0.0015;   // m: dense samples the near-symmetry test compares against
constexpr double kSymmetryTolerance = 0.0025;  // m: a flipped sample this close to the surface is unchanged
constexpr double kMinNearSymmetry = 0.6;       // fraction of the surface a half turn must keep
constexpr double kThroughWeight = 3.0;         // a contradicted sample outweighs a confirmed one
double depth_score(const DepthSupport& s) { return s.inliers - kThroughWeight * s.through; }
// Comparing poses of one object (a face's turns, half-turned twins): a sample hidden behind a
// nearer surface is neutral for verification (another object may cover it), but between twins the
// one that leaves more of the seen surface in front of its own is the worse explanation.
constexpr double kHiddenWeight = 1.0;
double twin_score(const DepthSupport& s) { return depth_score(s) - kHiddenWeight * (s.measured - s.inliers - s.through); }

Eigen::Vector3d box_centre(const ObjectModel& m, const Pose& X_CO) { return X_CO * m.boundary_box.X_AB.translation(); }
double min_half_extent(const ObjectModel& m) { return m.boundary_box.half_extents.minCoeff(); }

double model_diameter(const ObjectModel& m) { return m.diameter > 0.0 ? m.diameter : 2.0 * m.boundary_box.half_extents.norm(); }

// Model-only data for verification, the same every frame: computed once per model content and
// kept per thread (no locks; the closed loop recognizes the same models thousands of times).
struct ModelSamples {
  SurfaceSamples fine, coarse;
  std::vector<NearSymmetry> flips;
};

// A model and the exact bits of a pose (rotation and translation): equal keys give equal
// depth_support, so repeated evaluations are looked up (SupportMemo).
struct PoseKey {
  int model = 0;
  double X[12] = {};
  PoseKey(int m, const Pose& X_CO) : model(m) {
    Eigen::Map<Eigen::Matrix3d>{X} = X_CO.linear();
    Eigen::Map<Eigen::Vector3d>{X + 9} = X_CO.translation();
  }
  bool operator==(const PoseKey& o) const { return model == o.model && std::memcmp(X, o.X, sizeof(X)) == 0; }
};
struct PoseKeyHash {
  std::size_t operator()(const PoseKey& k) const {
    return static_cast<std::size_t>(hash_words(k.X, sizeof(k.X), hash_words(&k.model, sizeof(k.model))));
  }
};
using SupportMemo = std::unordered_map<PoseKey, DepthSupport, PoseKeyHash>;

// What sample_surface() and near_symmetries() read: the mesh (or, without one, the box) and the
// box. Compared exactly after the hash matches, so a model changed in place is never confused; a
// lookup hashes and compares the model where it is, and only a miss copies it.
std::uint64_t model_hash(const ObjectModel& m) {
  const Eigen::Matrix4d X_OB = m.boundary_box.X_AB.matrix();
  std::uint64_t h = hash_words(m.mesh.vertices.data(), m.mesh.vertices.size() * sizeof(Eigen::Vector3d));
  h = hash_words(m.mesh.triangles.data(), m.mesh.triangles.size() * sizeof(Eigen::Vector3i), h);
  h = hash_words(X_OB.data(), sizeof(double) * 16, h);
  return hash_words(m.boundary_box.half_extents.data(), sizeof(double) * 3, h);
}

struct ModelKey {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  Eigen::Matrix4d X_OB = Eigen::Matrix4d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  std::uint64_t hash = 0;

  ModelKey(const ObjectModel& m, std::uint64_t h)
      : vertices(m.mesh.vertices),
        triangles(m.mesh.triangles),
        X_OB(m.boundary_box.X_AB.matrix()),
        half_extents(m.boundary_box.half_extents),
        hash(h) {}
  bool matches(const ObjectModel& m, std::uint64_t h) const {
    return hash == h && vertices == m.mesh.vertices && triangles == m.mesh.triangles && X_OB == m.boundary_box.X_AB.matrix() &&
           half_extents == m.boundary_box.half_extents;
  }
};

constexpr std::size_t kModelCacheEntries = 8;

struct ModelCache {
  bool enabled = true;
  std::vector<std::pair<ModelKey, std::shared_ptr<const ModelSamples>>> entries;  // oldest first
};

ModelCache& model_cache() {
  thread_local ModelCache cache;
  return cache;
}

std::shared_ptr<const ModelSamples> compute_model_samples(const ObjectModel& m) {
  auto out = std::make_shared<ModelSamples>();
  out->fine = sample_surface(m, kSampleSpacing);
  out->coarse = sample_surface(m, kCoarseSpacing);
  out->flips = near_symmetries(m, out->fine, sample_surface(m, kReferenceSpacing), kSymmetryTolerance, kMinNearSymmetry);
  return out;
}

std::shared_ptr<const ModelSamples> model_samples(const ObjectModel& m) {
  ModelCache& cache = model_cache();
  if (!cache.enabled) return compute_model_samples(m);
  const std::uint64_t h = model_hash(m);
  for (const auto& [k, v] : cache.entries)
    if (k.matches(m, h)) return v;
  auto v = compute_model_samples(m);
  if (cache.entries.size() >= kModelCacheEntries) cache.entries.erase(cache.entries.begin());
  cache.entries.emplace_back(ModelKey(m, h), v);
  return v;
}

}  // namespace

void set_model_cache_enabled(bool enabled) {
  model_cache().enabled = enabled;
  if (!enabled) model_cache().entries.clear();
}

std::size_t model_cache_entries() { return model_cache().entries.size(); }

RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params) {
  return recognize_features(models, features, camera, params, nullptr);
}

RecognitionResult recognize_features(const std::vector<ObjectModel>& models, const SceneFeatures& features, const Camera& camera,
                                     const RecognitionParams& params, const DepthImage* depth) {
  RecognitionResult result = detail::recognize_without_features(models, features, camera, params, depth);
  result.features = features;
  return result;
}

RecognitionResult detail::recognize_without_features(const std::vector<ObjectModel>& models, const SceneFeatures& features,
                                                     const Camera& camera, const RecognitionParams& params,
                                                     const DepthImage* depth) {
  validate(params);
  const auto t_total = Clock::now();
  RecognitionResult result;
  RecognitionStats& st = result.stats;
  st.planes = static_cast<int>(features.planes.size());
  st.cylinders = params.cylinders ? static_cast<int>(features.cylinders.size()) : 0;
  const long long n = st.planes + st.cylinders;
  st.scene_pairs = n * (n - 1) / 2;
  const double slack = std::max(0.003, 0.5 * params.cluster_radius);

  std::vector<Hypothesis> detected, possible;
  const bool use_depth = depth != nullptr && params.verify;
  // Fine samples verify and rank; coarse ones (a few hundred per model) place, choose and gate.
  std::vector<std::shared_ptr<const ModelSamples>> model_data(models.size());
  if (use_depth)
    for (std::size_t mi = 0; mi < models.size(); ++mi) model_data[mi] = model_samples(models[mi]);
  // A third of the fine and a fifth of the coarse evaluations of a heap frame repeat a pose already
  // scored (the same hypothesis verified, ranked and compared with its twin): they are looked up.
  // Fine scores always keep their confirmed pixels: verification and the rivalry read them for
  // poses that the single-face search scored before (44 % of verification's evaluations were
  // such repeats, measured on light-section heaps), and keeping them costs little beside posing.
  SupportMemo fine_memo, coarse_memo;
  auto support_of = [&](const Hypothesis& h) -> const DepthSupport& {
    const PoseKey key(h.model, h.X_CO);
    if (const auto it = fine_memo.find(key); it != fine_memo.end()) return it->second;
    return fine_memo
        .emplace(key, depth_support(model_data[h.model]->fine, h.X_CO, *depth, camera.intrinsics, kInlierTolerance,
                                    kSeeThroughMargin, true))
        .first->second;
  };
  auto coarse_support = [&](const Hypothesis& h) -> const DepthSupport& {
    const PoseKey key(h.model, h.X_CO);
    if (const auto it = coarse_memo.find(key); it != coarse_memo.end()) return it->second;
    return coarse_memo
        .emplace(key, depth_support(model_data[h.model]->coarse, h.X_CO, *depth, camera.intrinsics, kInlierTolerance,
                                    kSeeThroughMargin))
        .first->second;
  };
  // Clearly contradicted hypotheses are dropped before refinement and fine verification.
  auto clearly_wrong = [&](const DepthSupport& s) {
    return (s.measured >= kMinVerifySamples / 2 && s.through_fraction() > 2.0 * kMaxSeeThrough) ||
           s.inliers < 0.5 * kMinInlierFraction * s.facing;
  };
  // The searches below (along a free line, a face's turns and shifts) move a pose only a little:
  // each reads only the coarse samples that can face the camera somewhere on its way (about half),
  // and its scores are those of all samples, bit for bit (samples_for_search).
  auto search_support = [&](const SurfaceSamples& samples, const Hypothesis& h) {
    return depth_support(samples, h.X_CO, *depth, camera.intrinsics, kInlierTolerance, kSeeThroughMargin);
  };
  // Coarse to fine along the free line: kLineStep apart, then halving the step around the best.
  auto place_on_line = [&](const Hypothesis& h, const PositionCluster& c) -> Eigen::Vector3d {
    const double lo = std::min(c.s_min, c.s_max), hi = std::max(c.s_min, c.s_max);
    double best_s = 0.5 * (lo + hi);
    if (hi - lo < kLineStep) return c.t_CO + best_s * c.free_direction_C;
    Hypothesis probe = h;
    probe.X_CO.translation() = c.t_CO + best_s * c.free_direction_C;  // the search moves it by (hi - lo) / 2
    const SurfaceSamples samples = samples_for_search(model_data[h.model]->coarse, probe.X_CO, Eigen::Vector3d::Zero(), 0.0,
                                                      0.5 * (hi - lo) * c.free_direction_C.norm() + 1e-6);
    auto inliers_at = [&](double s_i) {
      probe.X_CO.translation() = c.t_CO + s_i * c.free_direction_C;
      return depth_score(search_support(samples, probe));
    };
    const int n = std::min(kMaxLineSteps, static_cast<int>(std::floor((hi - lo) / kLineStep)) + 1);
    const double step = (hi - lo) / std::max(1, n - 1);
    double best = -1e300;
    for (int i = 0; i < n; ++i) {
      const double k = inliers_at(lo + i * step);
      if (k > best) {
        best = k;
        best_s = lo + i * step;
      }
    }
    for (double d = 0.5 * step; d >= 0.5 * kInlierTolerance; d *= 0.5) {
      const double centre = best_s;
      for (const double s_i : {centre - d, centre + d}) {
        if (s_i < lo || s_i > hi) continue;
        const double k = inliers_at(s_i);
        if (k > best) {
          best = k;
          best_s = s_i;
        }
      }
    }
    return c.t_CO + best_s * c.free_direction_C;
  };
  // A face's rectangle fixes its turn about the normal and its place in the plane only as well as
  // the noisy region's outline: measured on light-section heaps, the casting seen along its
  // cylinder axis was off by 0.05-0.12 rad about that axis and the pose then failed verification.
  // The image decides: coarse samples find the turn (a few degrees either way), fine ones settle
  // it and then small shifts along the rectangle axes. Returns the fine score.
  auto turn_face = [&](const Pose& X0, const ScenePlane& sp, double a) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(a, sp.normal_C.normalized()).toRotationMatrix();
    Pose X = X0;
    X.linear() = r * X0.linear();
    X.translation() = sp.rect_center_C + r * (X0.translation() - sp.rect_center_C);
    return X;
  };
  // A search's scores equal those of all coarse samples (above): the pose it ends at is remembered
  // as such, and the final gate on the coarse samples looks it up.
  auto remember_coarse = [&](const Hypothesis& h, const DepthSupport& s) { coarse_memo.emplace(PoseKey(h.model, h.X_CO), s); };
  // `untouched` is the coarse score of h as it comes (coarse_support(h)).
  auto find_face_turn = [&](Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples, double untouched) -> double {
    Hypothesis probe = h;
    DepthSupport best_s;
    double best_a = 0.0, best = untouched;
    for (double a = -kMaxFaceTurn; a <= kMaxFaceTurn + 1e-9; a += kFaceTurnStep) {
      if (std::abs(a) < 1e-9) continue;
      probe.X_CO = turn_face(h.X_CO, sp, a);
      const DepthSupport s = search_support(samples, probe);
      if (twin_score(s) > best) {
        best = twin_score(s);
        best_a = a;
        best_s = s;
      }
    }
    if (best_a == 0.0) return best;
    h.X_CO = turn_face(h.X_CO, sp, best_a);
    remember_coarse(h, best_s);
    return best;
  };
  // `start` is the coarse score of h as it comes: find_face_turn() returned it, on the same samples.
  auto settle_face = [&](Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples,
                         double start) -> double {  // fine score
    Hypothesis probe = h;
    DepthSupport best_s;
    bool moved = false;
    auto score = [&](const Pose& X) {
      probe.X_CO = X;
      DepthSupport s = search_support(samples, probe);
      const double sc = twin_score(s);
      return std::make_pair(sc, std::move(s));
    };
    const Pose X0 = h.X_CO;
    double best_a = 0.0, best = start;
    for (double d = 0.5 * kFaceTurnStep; d >= 0.2 * kFaceTurnStep; d *= 0.5) {
      const double centre = best_a;
      for (const double a : {centre - d, centre + d}) {
        auto [sc, s] = score(turn_face(X0, sp, a));
        if (sc > best) {
          best = sc;
          best_a = a;
          best_s = std::move(s);
          moved = true;
        }
      }
    }
    const Pose X1 = turn_face(X0, sp, best_a);
    Eigen::Vector3d best_d = Eigen::Vector3d::Zero();
    for (const double step : {kFaceShift, 0.5 * kFaceShift}) {
      const Eigen::Vector3d centre = best_d;
      for (const Eigen::Vector3d& dir : {sp.rect_axis_u_C, sp.rect_axis_v_C})
        for (const double sign : {-1.0, 1.0}) {
          const Eigen::Vector3d d = centre + sign * step * dir;
          Pose X = X1;
          X.translation() += d;
          auto [sc, s] = score(X);
          if (sc > best) {
            best = sc;
            best_d = d;
            best_s = std::move(s);
            moved = true;
          }
        }
    }
    h.X_CO = X1;
    h.X_CO.translation() += best_d;
    if (moved) remember_coarse(h, best_s);
    return twin_score(support_of(h));
  };
  std::vector<std::vector<Vote>> all_votes(models.size());
  for (std::size_t mi = 0; mi < models.size(); ++mi) {
    const ObjectModel& model = models[mi];
    if (usable_feature_count(model) < 2) {
      spdlog::warn("recognition: model '{}' has {} usable features (need 2); skipped", model.name, usable_feature_count(model));
      ++st.models_skipped;
      continue;
    }
    auto t0 = Clock::now();
    PairMatchCounts counts;
    std::vector<Vote>& votes = all_votes[mi];
    votes = match_pairs(model, static_cast<int>(mi), features, params, counts);
    HoughSpace hough(params.hough_bin);
    for (std::size_t v = 0; v < votes.size(); ++v) hough.add(votes[v].R_CO_folded, static_cast<int>(v));
    st.comparisons += counts.comparisons;
    st.far_pairs += counts.far_pairs;
    st.votes += counts.votes;
    st.hough_bytes += hough.bytes();
    st.hough_dense_bytes += hough.dense_bytes();
    st.voting_ms += ms_since(t0);

    t0 = Clock::now();
    const std::vector<Peak> peaks = find_peaks(hough, votes, model, static_cast<int>(mi), params);
    st.peaks_ms += ms_since(t0);
    std::set<std::int64_t> high_cells;
    for (const auto& p : peaks) {
      ++st.peaks;
      if (p.high)
        ++st.high_peaks;
      else
        ++st.low_peaks;
      if (p.high)
        for (int v : p.votes) high_cells.insert(hough.key(hough.cell_of(votes[v].R_CO_folded)));
    }
    for (const auto& [k, ids] : hough.cells())
      result.hough.push_back(
          {static_cast<int>(mi), hough.cell_center(hough.cell(k)), static_cast<int>(ids.size()), high_cells.count(k) > 0});

    for (const auto& peak : peaks) {
      t0 = Clock::now();
      const double radius = peak.high ? params.cluster_radius : params.conflict_tolerance;
      const auto clusters = cluster_positions(peak, votes, model, features, radius, slack);
      if (!clusters.empty()) st.invalid_vote_lines += clusters.front().invalid_votes;
      auto make = [&](const PositionCluster& c) {
        Hypothesis h;
        h.model = static_cast<int>(mi);
        h.X_CO.linear() = c.R_CO;
        h.X_CO.translation() = c.t_CO;
        h.peak_votes = peak.height();
        h.support = static_cast<int>(c.votes.size());
        h.features = features_of(c.votes, votes);
        return h;
      };
      // Beyond the paper: with a depth image, a low peak of a few votes (an object showing only a
      // cylinder and parallel faces cannot give more) is also tried as a detection, which then
      // must pass a stricter verification; it stays a possible object as well.
      const bool try_low = !peak.high && use_depth && peak.height() >= kMinVerifiedLowPeak;
      if (peak.high || try_low) {
        for (const auto& c : clusters) {
          Hypothesis h = make(c);
          h.low = !peak.high;
          // A position left free along a line is placed where the image confirms most surface;
          // verification then decides. Without an image, one vote alone is not a detection but a
          // possible object.
          if (use_depth && !c.determined) h.X_CO.translation() = place_on_line(h, c);
          if (h.support < 2 && peak.high) {
            Hypothesis p = make(c);
            p.positions = representative_positions(c, params.possible_interval);
            possible.push_back(std::move(p));
          }
          if (use_depth && clearly_wrong(coarse_support(h))) {
            ++st.rejected_by_verify;
            continue;
          }
          if (h.support >= 2 || use_depth) detected.push_back(std::move(h));
        }
        st.positions_ms += ms_since(t0);
      }
      if (!peak.high) {
        const int valid = peak.height() - (clusters.empty() ? 0 : clusters.front().invalid_votes);
        if (low_peak_consistent(clusters, valid)) {
          Hypothesis h = make(clusters.front());
          h.positions = representative_positions(clusters.front(), params.possible_interval);
          possible.push_back(std::move(h));
        }
        st.possible_ms += ms_since(t0);
      }
    }
    // Beyond the paper: an object showing one large face whole (the casting seen along its
    // cylinder axis) forms no pair; the face's rectangle fixes the pose up to a half turn and
    // the image decides, under the strict verification of low peaks.
    if (use_depth) {
      t0 = Clock::now();
      double largest = 0.0;
      for (const auto& mp : model.planes)
        if (!mp.ignore) largest = std::max(largest, mp.area);
      // An object showing several large faces would be posed from each of them, and all but one
      // pose suppressed as duplicates (31 of the 44 face poses per light-section frame that
      // passed verification were). A face pose that already passes the strict verification
      // holds the later planes lying on its other faces: they are not posed again. Measured over
      // 40 seeds of light-section, ideal and paper heaps: the same correct detections, one false
      // fewer on each heap preset, and 22 % fewer instructions after feature extraction.
      std::vector<char> held(features.planes.size(), 0), held_by_best;
      for (std::size_t pi = 0; pi < features.planes.size(); ++pi)
        for (std::size_t f = 0; f < model.planes.size() && !held[pi]; ++f) {
          // Ignored faces too: the block's base plane casts no pair votes (paper §7), yet a block
          // lying upside down shows nothing else that the range finder sees well.
          if (model.planes[f].area < kMinFaceShare * largest) continue;
          // The face's turns compete: only one the image prefers clearly over all the others is
          // tried (a face seen alone often cannot tell a half-turned twin apart). The two the
          // coarse samples prefer are turned into place first, then compared on fine ones.
          std::vector<std::pair<double, Hypothesis>> turns;
          for (const Pose& X : face_poses(model, static_cast<int>(f), features.planes[pi], kFaceMinFill, kFaceSlack)) {
            // A turn that a symmetry of the model maps onto an earlier one is the same pose: it
            // would tie with it and no turn could lead by the margin (a box's face half-turned).
            const bool same_pose = std::any_of(turns.begin(), turns.end(), [&](const auto& t) {
              return (t.second.X_CO.translation() - X.translation()).norm() < kSamePoseDistance &&
                     symmetric_rotation_angle(t.second.X_CO.linear(), X.linear(), model.symmetries) < kSamePoseAngle;
            });
            if (same_pose) continue;
            Hypothesis h;
            h.model = static_cast<int>(mi);
            h.X_CO = X;
            h.support = 1;
            h.low = true;
            h.face_plane = static_cast<int>(pi);
            h.features = {SceneRef{FeatureType::kPlane, static_cast<int>(pi)}};
            const double coarse_score = twin_score(coarse_support(h));
            turns.emplace_back(coarse_score, std::move(h));
          }
          std::stable_sort(turns.begin(), turns.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
          if (!turns.empty()) ++st.face_poses;
          Hypothesis best;
          double best_score = -1e300, second = -1e300;
          // Both are turned into place on coarse samples; only the one that fits better is also
          // shifted (settle_face), the other is scored where its turn left it: it only has to lose
          // by the margin. The same recall, precision and false detections on the 20-seed heaps and
          // the same §7 counts per seed, with 16 % less time in this stage.
          const std::size_t n_turns = std::min<std::size_t>(2, turns.size());
          std::vector<double> turned(n_turns);
          // The searches turn a pose by at most kMaxFaceTurn and then two halvings of the step, and
          // shift it by two steps on each of two axes.
          std::vector<SurfaceSamples> search(n_turns);
          std::vector<Pose> untouched(n_turns);
          for (std::size_t k = 0; k < n_turns; ++k) {
            untouched[k] = turns[k].second.X_CO;
            search[k] = samples_for_search(model_data[mi]->coarse, turns[k].second.X_CO, features.planes[pi].rect_center_C,
                                           kMaxFaceTurn + 0.75 * kFaceTurnStep, 1.5 * kFaceShift * std::sqrt(2.0));
            turned[k] = find_face_turn(turns[k].second, features.planes[pi], search[k], turns[k].first);
          }
          const std::size_t lead = (n_turns == 2 && turned[1] > turned[0]) ? 1 : 0;
          for (std::size_t k = 0; k < n_turns; ++k) {
            Hypothesis& h = turns[k].second;
            double score = k == lead ? settle_face(h, features.planes[pi], search[k], turned[k]) : twin_score(support_of(h));
            // A face seen whole with clean edges already gives the pose its rectangle fixes; the
            // coarse samples' turn and shift then only add their own noise (measured on the §7
            // layout: 5 of 6 blocks posed from one face scored better on fine samples untouched,
            // and the settled poses failed verification by seeing through their steep sides).
            // Both turns get the better of the two, so a twin does not win against a turn that
            // the coarse search moved off its face.
            // Only where the turned pose found some support at all (most scene planes fit some
            // face of the model by size and are explained by nothing): the fine check costs.
            if (turned[k] > 0.0 && (h.X_CO.matrix() - untouched[k].matrix()).cwiseAbs().maxCoeff() > 1e-9) {
              Hypothesis u = h;
              u.X_CO = untouched[k];
              const double su = twin_score(support_of(u));
              if (su > score) {
                score = su;
                h.X_CO = u.X_CO;
              }
            }
            if (score > best_score) {
              second = best_score;
              best_score = score;
              best = std::move(h);
            } else {
              second = std::max(second, score);
            }
          }
          if (best.features.empty() || best_score < second + kFaceMargin || clearly_wrong(coarse_support(best))) continue;
          const DepthSupport& s = support_of(best);
          if (s.inliers >= kMinLowInlierFraction * s.facing && s.inliers >= kMinInliers &&
              !(s.measured >= kMinVerifySamples && s.through_fraction() > kMaxLowSeeThrough)) {
            explain(model, features, best.X_CO, params, slack, &held_by_best);
            for (std::size_t pj = pi + 1; pj < features.planes.size(); ++pj)
              if (held_by_best[pj] && !held[pj]) {
                held[pj] = 1;
                ++st.faces_held;
              }
          }
          detected.push_back(std::move(best));
        }
      st.positions_ms += ms_since(t0);
    }
  }

  // Refinement first, so that verification and ranking see the better pose. Without a depth image
  // the refined pose is kept only when more patches agree with it than with the voted one (with the
  // same patches the clusters' least squares is already the better estimate, measured); with one,
  // the pose the image confirms more is kept.
  auto t0 = Clock::now();
  for (auto& h : detected) h.explained = explain(models[h.model], features, h.X_CO, params, slack);
  if (params.refine)
    for (auto& h : detected) {
      Hypothesis r = h;
      r.X_CO = refine_pose(models[h.model], features, h.X_CO, params);
      r.explained = explain(models[h.model], features, r.X_CO, params, slack);
      if (use_depth) {
        if (depth_score(coarse_support(r)) > depth_score(coarse_support(h))) h = std::move(r);
      } else if (r.explained.planes > h.explained.planes) {
        h = std::move(r);
      }
    }
  // A near-symmetric model (most of its surface unchanged by a half turn) votes both twins alike,
  // and whole-surface scores barely differ; the parts the half turn moves decide between them.
  if (use_depth)
    for (auto& h : detected)
      for (const auto& f : model_data[h.model]->flips) {
        const double own =
            distinct_score(f, h.X_CO, *depth, camera.intrinsics, kInlierTolerance, kSeeThroughMargin, kThroughWeight);
        Hypothesis twin = h;
        twin.X_CO = h.X_CO * f.S_O;
        if (distinct_score(f, twin.X_CO, *depth, camera.intrinsics, kInlierTolerance, kSeeThroughMargin, kThroughWeight) <= own)
          continue;
        // The whole surface must not speak against the twin (the distinct parts may be few).
        if (twin_score(support_of(twin)) < twin_score(support_of(h))) continue;
        twin.explained = explain(models[h.model], features, twin.X_CO, params, slack);
        h = std::move(twin);
      }
  // Half turns about the box axes through the symmetry centre map the seen faces of a plate-like
  // part onto their opposites; refined onto the patches, the twin that the image confirms clearly
  // more replaces the voted pose (the 180-degree flips of the casting). Measured: half turns
  // through the box centre as well add nothing on the casting heaps and double the cost.
  if (use_depth) {
    for (auto& h : detected) {
      const ObjectModel& m = models[h.model];
      const Eigen::Matrix3d R_OB = m.boundary_box.X_AB.linear();
      const Eigen::Vector3d c = m.symmetry_center_O;
      double best = twin_score(coarse_support(h));
      Hypothesis best_h = h;
      for (int axis = 0; axis < 3; ++axis) {
        Pose S = Pose::Identity();
        S.linear() = Eigen::AngleAxisd(M_PI, R_OB.col(axis)).toRotationMatrix();
        S.translation() = c - S.linear() * c;
        Hypothesis twin = h;
        twin.X_CO = refine_pose(m, features, h.X_CO * S, params);
        const double sc = twin_score(coarse_support(twin));
        // A half turn that is also a near-symmetry barely changes the whole-surface score (noise
        // decides, measured: as many right poses turned wrong as wrong ones right); the parts it
        // moves must agree.
        auto disputed = [&] {
          for (const auto& f : model_data[h.model]->flips)
            if ((f.S_O.linear() - S.linear()).cwiseAbs().maxCoeff() < 1e-6 &&
                distinct_score(f, twin.X_CO, *depth, camera.intrinsics, kInlierTolerance, kSeeThroughMargin, kThroughWeight) <=
                    distinct_score(f, h.X_CO, *depth, camera.intrinsics, kInlierTolerance, kSeeThroughMargin, kThroughWeight))
              return true;
          return false;
        };
        if (sc > best + kTwinMargin && !disputed()) {
          best = sc;
          twin.explained = explain(m, features, twin.X_CO, params, slack);
          best_h = std::move(twin);
        }
      }
      h = std::move(best_h);
    }
  }
  st.refine_ms = ms_since(t0);

  // Verification: a hypothesis whose model surface the sensor sees through is wrong.
  t0 = Clock::now();
  if (use_depth) {
    std::vector<Hypothesis> kept;
    for (auto& h : detected) {
      // With its confirmed pixels: the rivalry and the duplicate suppression below look them up.
      DepthSupport s = support_of(h);
      const double max_through = h.low ? kMaxLowSeeThrough : kMaxSeeThrough;
      // A pose from one face is only as exact as the region's outline; a fraction of a millimetre
      // off, the few measured samples on its steep sides fall beyond the silhouette (measured on
      // the §7 layout: 0.6 mm off gave 3.5-4.7 % seen through, the true pose none). Where that
      // alone would reject it, the fine samples settle it by sub-millimetre shifts in the face.
      if (h.face_plane >= 0 && s.measured >= kMinVerifySamples && s.through_fraction() > max_through &&
          s.through_fraction() <= kMaxFaceNudgeThrough * max_through) {
        const ScenePlane& sp = features.planes[h.face_plane];
        double best = twin_score(s);
        Hypothesis probe = h;
        for (const double step : {kFaceNudge, 0.5 * kFaceNudge}) {
          const Pose X0 = h.X_CO;
          for (const Eigen::Vector3d& dir : {sp.rect_axis_u_C, sp.rect_axis_v_C})
            for (const double sign : {-1.0, 1.0}) {
              probe.X_CO = X0;
              probe.X_CO.translation() += sign * step * dir;
              const DepthSupport sn = support_of(probe);
              if (twin_score(sn) > best) {
                best = twin_score(sn);
                h.X_CO = probe.X_CO;
                s = sn;
              }
            }
        }
      }
      const double min_inliers = h.low ? kMinLowInlierFraction : kMinInlierFraction;
      // A low hypothesis explains enough of its facing surface, or, where the sensor's shadows
      // leave much of it unmeasured, most of what was measured.
      const bool weak = h.low ? !(s.inliers >= min_inliers * s.facing || (s.inliers >= kMinLowMeasuredInliers * s.measured &&
                                                                          s.inliers >= kMinLowFacingInliers * s.facing))
                              : s.inliers < min_inliers * s.facing;
      // Fewer confirmed samples than any detection must hold free (below) is no object either: a
      // pose wholly outside the image, facing none, passed the fractions above with 0 of 0.
      if ((s.measured >= kMinVerifySamples && s.through_fraction() > max_through) || weak || s.inliers < kMinInliers) {
        ++st.rejected_by_verify;
        continue;
      }
      h.score = depth_score(s);
      h.rival_score = twin_score(s);
      kept.push_back(std::move(h));
    }
    detected = std::move(kept);
  }
  st.refine_ms += ms_since(t0);

  // Duplicate suppression: strongest first (most surface confirmed by the image, else most patches
  // explained); a hypothesis whose confirmed pixels a stronger one already took, or mostly made of
  // its features, or at the same pose, is the same object seen through other votes.
  t0 = Clock::now();
  std::stable_sort(detected.begin(), detected.end(), [](const Hypothesis& a, const Hypothesis& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.explained.planes != b.explained.planes) return a.explained.planes > b.explained.planes;
    if (std::abs(a.explained.fit - b.explained.fit) > 1e-6) return a.explained.fit > b.explained.fit;
    if (a.support != b.support) return a.support > b.support;
    return a.peak_votes > b.peak_votes;
  });
  std::vector<Hypothesis> accepted;
  const RotationAngleBound same_turn(2.0 * params.hough_bin);  // rotations this close are one orientation
  std::vector<SceneRef> explained;
  // Claims on a grid of kClaimCell-pixel cells: samples are a few pixels apart, so two poses of the
  // same surface confirm neighbouring pixels rather than the same ones.
  std::vector<char> claimed;
  const int claim_cols = use_depth ? depth->width / kClaimCell + 1 : 0;
  auto claim_cell = [&](std::int32_t px) {
    return (px / depth->width) / kClaimCell * claim_cols + (px % depth->width) / kClaimCell;
  };
  if (use_depth) claimed.assign(static_cast<std::size_t>(claim_cols) * (depth->height / kClaimCell + 1), 0);
  // The distinct cells of some pixels in increasing order, through a bitmap over the grid: set,
  // then read back (and cleared) between the lowest and the highest word touched.
  std::vector<std::uint64_t> cell_bits((claimed.size() + 63) / 64, 0);
  auto sorted_cells = [&](const std::vector<std::int32_t>& pixels) {
    std::vector<std::int32_t> cells;
    if (pixels.empty()) return cells;
    std::size_t lo = cell_bits.size(), hi = 0;
    for (const auto px : pixels) {
      const auto c = static_cast<std::size_t>(claim_cell(px));
      cell_bits[c / 64] |= std::uint64_t{1} << (c % 64);
      lo = std::min(lo, c / 64);
      hi = std::max(hi, c / 64);
    }
    for (std::size_t w = lo; w <= hi; ++w) {
      for (std::uint64_t b = cell_bits[w]; b != 0; b &= b - 1)
        cells.push_back(static_cast<std::int32_t>(64 * w + static_cast<std::size_t>(__builtin_ctzll(b))));
      cell_bits[w] = 0;
    }
    return cells;
  };
  // A single-face pose and a rival turned otherwise that confirm mostly the same cells explain one
  // object; the order above counts confirmed samples only, so a block's half-turned twin posed from
  // another of its faces could win on them while hiding much of its surface behind the seen one
  // (§7 seed 3: the twin confirmed 121 samples and hid 66, the true pose 118 and 3). The rival
  // that explains the seen surface better stays.
  if (use_depth) {
    std::vector<RivalPose> rivals(detected.size());
    for (std::size_t i = 0; i < detected.size(); ++i) {
      const Hypothesis& h = detected[i];
      RivalPose& r = rivals[i];
      r.model = h.model;
      r.R_CO = h.X_CO.linear();
      r.single_face = h.face_plane >= 0;
      r.score = h.rival_score;
      r.cells = sorted_cells(support_of(h).inlier_pixels);
    }
    RivalParams rp;
    rp.min_angle = 2.0 * params.hough_bin;
    rp.min_overlap = kRivalOverlap;
    rp.min_shared = kMinInliers;
    rp.margin = kFaceMargin;
    const std::vector<char> beaten = beaten_rivals(rivals, models, rp);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < detected.size(); ++i)
      if (!beaten[i]) detected[kept++] = std::move(detected[i]);
    st.suppressed += static_cast<int>(detected.size() - kept);
    detected.resize(kept);
  }
  for (auto& h : detected) {
    const ObjectModel& model = models[h.model];
    bool duplicate = false;
    for (const auto& a : accepted) {
      if (!use_depth && overlap_fraction(h.features, a.features) >= 0.5) duplicate = true;
      if (a.model == h.model && (a.X_CO.translation() - h.X_CO.translation()).norm() < 0.1 * model_diameter(model) &&
          same_turn.below(a.X_CO.linear(), h.X_CO.linear(), model.symmetries))
        duplicate = true;
      // Two solids cannot share their centres: a differently turned pose there (e.g. the half turn
      // that maps a plane and a cylinder axis onto themselves) is the same object, weaker.
      if (use_depth && (box_centre(models[a.model], a.X_CO) - box_centre(model, h.X_CO)).norm() <
                           std::min(min_half_extent(models[a.model]), min_half_extent(model)))
        duplicate = true;
    }
    DepthSupport s;
    if (use_depth && !duplicate) {
      s = support_of(h);
      int free = 0;
      for (const auto px : s.inlier_pixels) free += claimed[claim_cell(px)] ? 0 : 1;
      if (free < kMinFreeInlierFraction * static_cast<double>(s.inliers) || free < kMinInliers) duplicate = true;
    }
    if (duplicate) {
      ++st.suppressed;
      continue;
    }
    for (const auto px : s.inlier_pixels) claimed[claim_cell(px)] = 1;
    accepted.push_back(h);
    for (const auto& f : h.features)
      if (std::find(explained.begin(), explained.end(), f) == explained.end()) explained.push_back(f);
  }
  st.positions_ms += ms_since(t0);

  t0 = Clock::now();
  std::vector<Hypothesis> kept_possible;
  for (auto& h : possible) {
    if (overlap_fraction(h.features, explained) >= 1.0) continue;  // its patches belong to detections
    if (use_depth) {
      // A representative position the sensor sees through (floor or objects behind where it
      // would be) is not possible; an object with none left is dropped.
      std::vector<Eigen::Vector3d> kept;
      Hypothesis probe = h;
      for (const auto& t : h.positions) {
        probe.X_CO.translation() = t;
        const DepthSupport s = coarse_support(probe);
        if (s.measured < kMinVerifySamples / 2 || s.through_fraction() <= kMaxPossibleSeeThrough) kept.push_back(t);
      }
      if (kept.empty()) continue;
      h.positions = std::move(kept);
    }
    const ObjectModel& model = models[h.model];
    bool duplicate = false;
    for (const auto& a : accepted) {
      if (a.model != h.model || !same_turn.below(a.X_CO.linear(), h.X_CO.linear(), model.symmetries)) continue;
      for (const auto& p : h.positions)
        if ((p - a.X_CO.translation()).norm() < 0.25 * model_diameter(model)) duplicate = true;
    }
    for (const auto& k : kept_possible)
      if (k.model == h.model && overlap_fraction(h.features, k.features) >= 1.0 &&
          same_turn.below(k.X_CO.linear(), h.X_CO.linear(), model.symmetries))
        duplicate = true;
    if (!duplicate) kept_possible.push_back(std::move(h));
  }
  st.possible_ms += ms_since(t0);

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
  for (const auto& h : kept_possible) {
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
  st.detected = static_cast<int>(result.detected.size());
  st.possible = static_cast<int>(result.possible.size());
  st.votes_pct_of_pairs = st.scene_pairs > 0 ? 100.0 * st.votes / st.scene_pairs : 0.0;
  st.votes_pct_of_comparisons = st.comparisons > 0 ? 100.0 * st.votes / st.comparisons : 0.0;
  st.features_ms = features.normals_ms + features.regions_ms;
  st.total_ms = ms_since(t_total);
  return result;
}

}  // namespace binpick::recognition
