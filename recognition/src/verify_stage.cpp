// Verification (beyond the paper): a hypothesis whose model surface the sensor sees through, or of
// whose facing surface the image confirms too little, is no object.
#include "outline.hpp"
#include "stages.hpp"

#include <utility>

namespace binpick::recognition::detail {

namespace {

// A pose from one face is only as exact as the region's outline; a fraction of a millimetre off, the
// few measured samples on its steep sides fall beyond the silhouette (on the §7 layout 0.6 mm off gave
// 3.5-4.7 % seen through, the true pose none). Where that alone would reject it, the fine samples
// settle it by sub-millimetre shifts in the face.
void nudge_face_pose(Frame& f, Hypothesis& h, DepthSupport& s) {
  DepthScorer& scorer = *f.scorer;
  const FacePoseParams& p = f.params.single_face;
  const ScenePlane& sp = f.features.planes[h.face_plane];
  double best = scorer.twin_score(s);
  Hypothesis probe = h;
  for (const double step : {p.nudge, 0.5 * p.nudge}) {
    const Pose X0 = h.X_CO;
    for (const Eigen::Vector3d& dir : {sp.rect_axis_u_C, sp.rect_axis_v_C})
      for (const double sign : {-1.0, 1.0}) {
        probe.X_CO = X0;
        probe.X_CO.translation() += sign * step * dir;
        const DepthSupport sn = scorer.fine(probe);
        if (scorer.twin_score(sn) > best) {
          best = scorer.twin_score(sn);
          h.X_CO = probe.X_CO;
          s = sn;
        }
      }
  }
}

// A pose inside a larger surface of something else: that surface carries on past its outline.
bool runs_on(Frame& f, const Hypothesis& h) {
  const VerifyParams& v = f.params.verification;
  if (v.max_outline_continuation >= 1.0) return false;
  const OutlineSupport o =
      outline_support(f.scorer->fine_samples(h), h.X_CO, *f.depth, f.camera.intrinsics, v.inlier_tolerance, v.claim_cell_px);
  return o.tested >= v.min_outline_cells && o.continued_fraction() > v.max_outline_continuation;
}

}  // namespace

void verify_hypotheses(Frame& f, std::vector<Hypothesis>& detected) {
  if (!f.use_depth()) return;
  const VerifyParams& v = f.params.verification;
  const LowPeakParams& low = f.params.low_peaks;
  std::vector<Hypothesis> kept;
  for (auto& h : detected) {
    // With its confirmed pixels: the rivalry and the duplicate suppression look them up.
    DepthSupport s = f.scorer->fine(h);
    const double max_through = h.low ? low.max_see_through : v.max_see_through;
    if (h.face_plane >= 0 && s.measured >= v.min_samples && s.through_fraction() > max_through &&
        s.through_fraction() <= f.params.single_face.max_nudge_see_through * max_through)
      nudge_face_pose(f, h, s);
    const double min_inliers = h.low ? low.min_inlier_fraction : v.min_inlier_fraction;
    // A low hypothesis explains enough of its facing surface, or, where the sensor's shadows leave
    // much of it unmeasured, most of what was measured.
    const bool weak = h.low ? !(s.inliers >= min_inliers * s.facing || (s.inliers >= low.min_measured_inliers * s.measured &&
                                                                        s.inliers >= low.min_facing_inliers * s.facing))
                            : s.inliers < min_inliers * s.facing;
    // Fewer confirmed samples than any detection must hold free (suppression) is no object either: a
    // pose wholly outside the image, facing none, passes the fractions above with 0 of 0.
    if ((s.measured >= v.min_samples && s.through_fraction() > max_through) || weak || s.inliers < v.min_inliers ||
        runs_on(f, h)) {
      ++f.stats.rejected_by_verify;
      continue;
    }
    h.score = f.scorer->depth_score(s);
    h.rival_score = f.scorer->twin_score(s);
    kept.push_back(std::move(h));
  }
  detected = std::move(kept);
}

}  // namespace binpick::recognition::detail
