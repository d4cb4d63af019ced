// Beyond the paper: an object showing one large face whole (the casting seen along its cylinder
// axis) forms no pair; the face's rectangle fixes the pose up to a half turn and the image decides,
// under the strict verification of low peaks.
#include "binpick/core/timing.hpp"
#include "face_poses.hpp"
#include "search_samples.hpp"
#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace binpick::recognition::detail {

namespace {

// Two poses equal up to rounding (m and rad): a turn that a symmetry maps onto an earlier one.
constexpr double kSamePoseDistance = 1e-6;
constexpr double kSamePoseAngle = 1e-6;

// The turns of face `f` that put it onto scene plane `pi`, each with its coarse score, best first.
// A turn that a symmetry of the model maps onto an earlier one is the same pose: it would tie with it
// and no turn could lead by the margin (a box's face half-turned).
std::vector<std::pair<double, Hypothesis>> face_turns(Frame& f, int m, int face, int pi) {
  const ObjectModel& model = f.object(m);
  const FacePoseParams& p = f.params.single_face;
  std::vector<std::pair<double, Hypothesis>> turns;
  for (const Pose& X : face_poses(model, face, f.features.planes[pi], p.min_fill, p.slack)) {
    const bool same_pose = std::any_of(turns.begin(), turns.end(), [&](const auto& t) {
      return (t.second.X_CO.translation() - X.translation()).norm() < kSamePoseDistance &&
             symmetric_rotation_angle(t.second.X_CO.linear(), X.linear(), model.symmetries) < kSamePoseAngle;
    });
    if (same_pose) continue;
    Hypothesis h;
    h.model = m;
    h.X_CO = X;
    h.support = 1;
    h.low = true;
    h.face_plane = pi;
    h.features = {SceneRef{FeatureType::kPlane, pi}};
    const double coarse_score = f.scorer->twin_score(f.scorer->coarse(h));
    turns.emplace_back(coarse_score, std::move(h));
  }
  std::stable_sort(turns.begin(), turns.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  return turns;
}

// The face's turns compete: only one the image prefers clearly over all the others is tried (a face
// seen alone often cannot tell a half-turned twin apart). The two the coarse samples prefer are
// turned into place; only the one that fits better is also shifted (settle_face), the other is
// scored where its turn left it: it only has to lose by the margin. Returns the best and its lead.
std::pair<Hypothesis, bool> best_turn(Frame& f, int m, int pi, std::vector<std::pair<double, Hypothesis>>& turns) {
  const FacePoseParams& p = f.params.single_face;
  DepthScorer& scorer = *f.scorer;
  const ScenePlane& sp = f.features.planes[pi];
  Hypothesis best;
  double best_score = -1e300, second = -1e300;
  const std::size_t n_turns = std::min<std::size_t>(2, turns.size());
  std::vector<double> turned(n_turns);
  // The searches turn a pose by at most max_turn and then two halvings of the step, and shift it by
  // two steps on each of two axes.
  std::vector<SurfaceSamples> search(n_turns);
  std::vector<const SurfaceSamples*> base(n_turns);
  std::vector<Pose> untouched(n_turns);
  for (std::size_t k = 0; k < n_turns; ++k) {
    untouched[k] = turns[k].second.X_CO;
    base[k] = &scorer.coarse_samples(turns[k].second);
    search[k] = samples_for_search(*base[k], turns[k].second.X_CO, sp.rect_center_C, p.max_turn + 0.75 * p.turn_step,
                                   1.5 * p.shift * std::sqrt(2.0));
    turned[k] = find_face_turn(f, turns[k].second, sp, search[k], *base[k], turns[k].first);
  }
  const std::size_t lead = (n_turns == 2 && turned[1] > turned[0]) ? 1 : 0;
  for (std::size_t k = 0; k < n_turns; ++k) {
    Hypothesis& h = turns[k].second;
    double score = k == lead ? settle_face(f, h, sp, search[k], *base[k], turned[k]) : scorer.twin_score(scorer.fine(h));
    // A face seen whole with clean edges already gives the pose its rectangle fixes; the coarse
    // samples' turn and shift then only add their own noise (on the §7 layout 5 of 6 blocks posed
    // from one face scored better untouched, and the settled poses failed verification by seeing
    // through their steep sides). Both turns get the better of the two, so a twin does not win
    // against a turn that the coarse search moved off its face. Only where the turned pose found
    // some support at all (most scene planes fit some face of the model by size and are explained
    // by nothing): the fine check costs.
    if (turned[k] > 0.0 && (h.X_CO.matrix() - untouched[k].matrix()).cwiseAbs().maxCoeff() > 1e-9) {
      Hypothesis u = h;
      u.X_CO = untouched[k];
      const double su = scorer.twin_score(scorer.fine(u));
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
  const bool leads = !best.features.empty() && best_score >= second + p.margin && !scorer.clearly_wrong(scorer.coarse(best));
  return {std::move(best), leads};
}

}  // namespace

void face_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected) {
  const auto t0 = SteadyClock::now();
  const ObjectModel& model = f.object(m);
  const SceneFeatures& features = f.features;
  const VerifyParams& v = f.params.verification;
  const LowPeakParams& low = f.params.low_peaks;
  double largest = 0.0;
  for (const auto& mp : model.planes)
    if (!mp.ignore) largest = std::max(largest, mp.area);
  // An object showing several large faces would be posed from each of them, and all but one pose
  // suppressed as duplicates. A face pose that already passes the strict verification holds the
  // later planes lying on its other faces: they are not posed again.
  std::vector<char> held(features.planes.size(), 0), held_by_best;
  for (std::size_t pi = 0; pi < features.planes.size(); ++pi)
    for (std::size_t face = 0; face < model.planes.size() && !held[pi]; ++face) {
      // Ignored faces too: the block's base plane casts no pair votes (paper §7), yet a block lying
      // upside down shows nothing else that the range finder sees well.
      if (model.planes[face].area < f.params.single_face.min_share * largest) continue;
      auto turns = face_turns(f, m, static_cast<int>(face), static_cast<int>(pi));
      if (!turns.empty()) ++f.stats.face_poses;
      auto [best, leads] = best_turn(f, m, static_cast<int>(pi), turns);
      if (!best.features.empty()) f.record_one("face turns", best);
      if (!leads) continue;
      const DepthSupport& s = f.scorer->fine(best);
      if (s.inliers >= low.min_inlier_fraction * s.facing && s.inliers >= v.min_inliers &&
          !(s.measured >= v.min_samples && s.through_fraction() > low.max_see_through)) {
        explain(model, features, best.X_CO, f.params, f.slack, &held_by_best);
        for (std::size_t pj = pi + 1; pj < features.planes.size(); ++pj)
          if (held_by_best[pj] && !held[pj]) {
            held[pj] = 1;
            ++f.stats.faces_held;
          }
      }
      detected.push_back(std::move(best));
    }
  f.stats.positions_ms += ms_since(t0);
}

}  // namespace binpick::recognition::detail
