// Possible objects (paper §5) after detection: those whose patches all belong to detections, whose
// every representative position the image contradicts, or that repeat a detection or each other go.
#include "stages.hpp"

#include <utility>

namespace binpick::recognition::detail {

namespace {

double model_diameter(const ObjectModel& m) { return m.diameter > 0.0 ? m.diameter : 2.0 * m.boundary_box.half_extents.norm(); }

}  // namespace

std::vector<Hypothesis> filter_possible(Frame& f, std::vector<Hypothesis> possible, const std::vector<Hypothesis>& accepted,
                                        const std::vector<SceneRef>& explained) {
  const VerifyParams& v = f.params.verification;
  const RotationAngleBound same_turn(2.0 * f.params.hough_bin);  // rotations this close are one orientation
  std::vector<Hypothesis> kept_possible;
  for (auto& h : possible) {
    // Its patches belong to detections (a point-pair pose that lies on no patch has none to compare).
    if (!h.features.empty() && overlap_fraction(h.features, explained) >= 1.0) continue;
    if (f.use_depth()) {
      // A representative position the sensor sees through (floor or objects behind where it would
      // be) is not possible; an object with none left is dropped.
      std::vector<Eigen::Vector3d> kept;
      Hypothesis probe = h;
      for (const auto& t : h.positions) {
        probe.X_CO.translation() = t;
        const DepthSupport s = f.scorer->coarse(probe);
        if (s.measured < v.min_samples / 2 || s.through_fraction() <= v.max_possible_see_through) kept.push_back(t);
      }
      if (kept.empty()) continue;
      h.positions = std::move(kept);
    }
    const ObjectModel& model = f.object(h.model);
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
  return kept_possible;
}

}  // namespace binpick::recognition::detail
