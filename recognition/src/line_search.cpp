// Placing a pose whose votes leave its position free along a line (two parallel-edged planes): the
// image decides where on the line the model's surface is confirmed most.
#include "search_samples.hpp"
#include "stages.hpp"

#include <algorithm>
#include <cmath>

namespace binpick::recognition::detail {

// Coarse to fine along the free line: search.line_step apart, then halving the step around the best.
// The search moves a pose only a little: it reads only the coarse samples that can face the camera
// somewhere on its way (about half), with the scores of all samples, bit for bit (samples_for_search).
Eigen::Vector3d place_on_line(Frame& f, const Hypothesis& h, const PositionCluster& c) {
  const PoseSearchParams& p = f.params.search;
  const double lo = std::min(c.s_min, c.s_max), hi = std::max(c.s_min, c.s_max);
  double best_s = 0.5 * (lo + hi);
  if (hi - lo < p.line_step) return c.t_CO + best_s * c.free_direction_C;
  Pose probe = h.X_CO;
  probe.translation() = c.t_CO + best_s * c.free_direction_C;  // the search moves it by (hi - lo) / 2
  Hypothesis at_start = h;
  at_start.X_CO = probe;
  const SurfaceSamples samples = samples_for_search(f.scorer->coarse_samples(at_start), probe, Eigen::Vector3d::Zero(), 0.0,
                                                    0.5 * (hi - lo) * c.free_direction_C.norm() + 1e-6);
  auto inliers_at = [&](double s_i) {
    probe.translation() = c.t_CO + s_i * c.free_direction_C;
    return f.scorer->depth_score(f.scorer->search(samples, probe));
  };
  const int n = std::min(p.max_line_steps, static_cast<int>(std::floor((hi - lo) / p.line_step)) + 1);
  const double step = (hi - lo) / std::max(1, n - 1);
  double best = -1e300;
  for (int i = 0; i < n; ++i) {
    const double k = inliers_at(lo + i * step);
    if (k > best) {
      best = k;
      best_s = lo + i * step;
    }
  }
  for (double d = 0.5 * step; d >= 0.5 * f.params.verification.inlier_tolerance; d *= 0.5) {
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
}

}  // namespace binpick::recognition::detail
