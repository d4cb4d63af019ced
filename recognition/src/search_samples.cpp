// samples_for_search: the angle between a sample's normal and its line of sight bounds what a small
// move can change.
#include "search_samples.hpp"

#include "simd_level.hpp"
#include "verify_simd.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace binpick::recognition {

SurfaceSamples samples_for_search(const SurfaceSamples& all, const Pose& X_CO, const Eigen::Vector3d& centre_C, double max_turn,
                                  double max_shift) {
  SurfaceSamples out;
  out.spacing = all.spacing;
  const Eigen::Matrix3d R = X_CO.linear();
  const std::size_t count = all.p_O.size();
  out.p_O.reserve(count);
  out.n_O.reserve(count);
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  const detail::SimdLevel level = detail::simd_level();
  if (level != detail::SimdLevel::kSse2 && all.column_count == count && count > 0) {
    // The same test as below, eight samples at a time on the columns (verify_simd.hpp).
    static thread_local std::vector<std::uint8_t> keep;
    keep.resize((count + 7) / 8);
    detail::SearchKeepArgs a;
    a.x = all.columns.data();
    a.stride = all.column_stride;
    a.count = count;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a.R[3 * r + c] = R(r, c);
      a.t[r] = X_CO.translation()[r];
      a.centre[r] = centre_C[r];
    }
    a.max_turn = max_turn;
    a.max_shift = max_shift;
    a.keep = keep.data();
    if (level == detail::SimdLevel::kAvx512)
      detail::search_keep_avx512(a);
    else
      detail::search_keep_avx2(a);
    for (std::size_t i = 0; i < count; ++i)
      if ((keep[i / 8] >> (i % 8)) & 1) {
        out.p_O.push_back(all.p_O[i]);
        out.n_O.push_back(all.n_O[i]);
      }
    group_samples(out);
    return out;
  }
#endif
  for (std::size_t i = 0; i < count; ++i) {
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
