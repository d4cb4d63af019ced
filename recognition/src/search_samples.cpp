// samples_for_search: the angle between a sample's normal and its line of sight bounds what a small
// move can change.
#include "binpick/recognition/search_samples.hpp"

#include <cmath>

namespace binpick::recognition {

SurfaceSamples samples_for_search(const SurfaceSamples& all, const Pose& X_CO, const Eigen::Vector3d& centre_C,
                                  double max_turn, double max_shift) {
  SurfaceSamples out;
  out.spacing = all.spacing;
  const Eigen::Matrix3d R = X_CO.linear();
  out.p_O.reserve(all.p_O.size());
  out.n_O.reserve(all.p_O.size());
  for (std::size_t i = 0; i < all.p_O.size(); ++i) {
    const Eigen::Vector3d p = X_CO * all.p_O[i];
    const double dist = p.norm(), moved = max_turn * (p - centre_C).norm() + max_shift;
    // The normal turns by at most max_turn and the line of sight by at most moved / (dist - moved)
    // (the angle a displacement `moved` subtends at distance `dist`). A sample faces the camera when
    // that angle is below 90°, so it is kept while it is below 90° plus both (1 mrad for rounding).
    // reach >= sin(reach) keeps a few more samples than needed (never fewer) without a sine each.
    const double reach = dist > moved ? max_turn + moved / (dist - moved) + 1e-3 : M_PI;
    if (reach >= 0.5 * M_PI || (R * all.n_O[i]).dot(p) < reach * dist) {
      out.p_O.push_back(all.p_O[i]);
      out.n_O.push_back(all.n_O[i]);
    }
  }
  group_samples(out);  // the kept samples of a face stay consecutive: the group skip still applies
  return out;
}

}  // namespace binpick::recognition
