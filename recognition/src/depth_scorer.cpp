// Depth scores of pose hypotheses against the frame's image, looked up when a pose repeats (the same
// hypothesis is verified, ranked and compared with its twin: a third of the fine and a fifth of the
// coarse evaluations of a heap frame are repeats).
#include "binpick/core/hash.hpp"
#include "stages.hpp"

#include <utility>

namespace binpick::recognition::detail {

PoseKey::PoseKey(int m, const Pose& X_CO) : model(m) {
  Eigen::Map<Eigen::Matrix3d>{X} = X_CO.linear();
  Eigen::Map<Eigen::Vector3d>{X + 9} = X_CO.translation();
}

std::size_t PoseKeyHash::operator()(const PoseKey& k) const {
  return static_cast<std::size_t>(hash_words(k.X, sizeof(k.X), hash_words(&k.model, sizeof(k.model))));
}

DepthScorer::DepthScorer(const std::vector<RecognitionModel>& models, const DepthImage& depth, const CameraIntrinsics& intrinsics,
                         const VerifyParams& params, WorkspaceData& workspace)
    : models_(models), depth_(depth), intrinsics_(intrinsics), params_(params), ws_(workspace) {}

namespace {

const SurfaceSamples& seen(const ViewSamples& views, const SurfaceSamples& all, const Eigen::Vector3d& centre_O,
                           const Pose& X_CO) {
  return views.empty() ? all : views.seen_from(views.nearest(ViewSamples::view_direction(X_CO, centre_O)));
}

}  // namespace

const SurfaceSamples& DepthScorer::fine_samples(const Hypothesis& h) const {
  const detail::CompiledModel& c = models_[h.model].compiled();
  return seen(c.fine_views, c.fine, c.view_centre_O, h.X_CO);
}

const SurfaceSamples& DepthScorer::coarse_samples(const Hypothesis& h) const {
  const detail::CompiledModel& c = models_[h.model].compiled();
  return seen(c.coarse_views, c.coarse, c.view_centre_O, h.X_CO);
}

const DepthSupport& DepthScorer::fine(const Hypothesis& h) {
  const PoseKey key(h.model, h.X_CO);
  if (const auto it = ws_.fine_memo.find(key); it != ws_.fine_memo.end()) return it->second;
  return ws_.fine_memo
      .emplace(key, depth_support(fine_samples(h), h.X_CO, depth_, intrinsics_, params_.inlier_tolerance,
                                  params_.see_through_margin, true))
      .first->second;
}

const DepthSupport& DepthScorer::coarse(const Hypothesis& h) {
  const PoseKey key(h.model, h.X_CO);
  if (const auto it = ws_.coarse_memo.find(key); it != ws_.coarse_memo.end()) return it->second;
  return ws_.coarse_memo
      .emplace(key, depth_support(coarse_samples(h), h.X_CO, depth_, intrinsics_, params_.inlier_tolerance,
                                  params_.see_through_margin))
      .first->second;
}

DepthSupport DepthScorer::search(const SurfaceSamples& samples, const Pose& X_CO) const {
  return depth_support(samples, X_CO, depth_, intrinsics_, params_.inlier_tolerance, params_.see_through_margin);
}

void DepthScorer::remember_coarse(const Hypothesis& h, const DepthSupport& s, const SurfaceSamples& base) {
  if (&coarse_samples(h) == &base) ws_.coarse_memo.emplace(PoseKey(h.model, h.X_CO), s);
}

bool DepthScorer::clearly_wrong(const DepthSupport& s) const {
  return (s.measured >= params_.min_samples / 2 && s.through_fraction() > 2.0 * params_.max_see_through) ||
         s.inliers < 0.5 * params_.min_inlier_fraction * s.facing;
}

double DepthScorer::distinct(const NearSymmetry& f, const Pose& X_CO) const {
  return distinct_score(f, X_CO, depth_, intrinsics_, params_.inlier_tolerance, params_.see_through_margin,
                        params_.through_weight);
}

}  // namespace binpick::recognition::detail
