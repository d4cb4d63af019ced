// Settling a pose posed from one face: its rectangle fixes the turn about the normal and the place in
// the plane only as well as the noisy region's outline (the casting seen along its cylinder axis was
// off by 0.05-0.12 rad about that axis on light-section heaps, and then failed verification). The
// image decides: coarse samples find the turn, then small shifts along the rectangle axes.
#include "stages.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <utility>

namespace binpick::recognition::detail {

Pose turn_face(const Pose& X0, const ScenePlane& sp, double a) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(a, sp.normal_C.normalized()).toRotationMatrix();
  Pose X = X0;
  X.linear() = r * X0.linear();
  X.translation() = sp.rect_center_C + r * (X0.translation() - sp.rect_center_C);
  return X;
}

// A search's scores equal those of all coarse samples: the pose it ends at is remembered as such,
// and the final gate on the coarse samples looks it up.
double find_face_turn(Frame& f, Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples, const SurfaceSamples& base,
                      double untouched) {
  const FacePoseParams& p = f.params.single_face;
  DepthScorer& scorer = *f.scorer;
  DepthSupport best_s;
  double best_a = 0.0, best = untouched;
  for (double a = -p.max_turn; a <= p.max_turn + 1e-9; a += p.turn_step) {
    if (std::abs(a) < 1e-9) continue;
    const DepthSupport s = scorer.search(samples, turn_face(h.X_CO, sp, a));
    if (scorer.twin_score(s) > best) {
      best = scorer.twin_score(s);
      best_a = a;
      best_s = s;
    }
  }
  if (best_a == 0.0) return best;
  h.X_CO = turn_face(h.X_CO, sp, best_a);
  scorer.remember_coarse(h, best_s, base);
  return best;
}

double settle_face(Frame& f, Hypothesis& h, const ScenePlane& sp, const SurfaceSamples& samples, const SurfaceSamples& base,
                   double start) {
  const FacePoseParams& p = f.params.single_face;
  DepthScorer& scorer = *f.scorer;
  DepthSupport best_s;
  bool moved = false;
  auto score = [&](const Pose& X) {
    DepthSupport s = scorer.search(samples, X);
    const double sc = scorer.twin_score(s);
    return std::make_pair(sc, std::move(s));
  };
  const Pose X0 = h.X_CO;
  double best_a = 0.0, best = start;
  for (double d = 0.5 * p.turn_step; d >= 0.2 * p.turn_step; d *= 0.5) {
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
  for (const double step : {p.shift, 0.5 * p.shift}) {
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
  if (moved) scorer.remember_coarse(h, best_s, base);
  return scorer.twin_score(scorer.fine(h));
}

}  // namespace binpick::recognition::detail
