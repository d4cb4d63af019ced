// The outline test of verification (beyond the paper): a posed part ends where its surface ends.
// A pose that sits inside a larger surface of something else (a cap posed into a box's top face, a
// plate into the bin floor) explains the samples it covers as well as the true part would; what
// gives it away is that the measured surface carries on, in the part's own tangent plane, past the
// part's outline, where a real part shows a step down to what lies under it, or something nearer.
#pragma once

#include "verify.hpp"

namespace binpick::recognition {

struct OutlineSupport {
  int tested = 0;     ///< cells just outside the outline beside a face seen within 60° of head-on, with a depth
  int continued = 0;  ///< of those, measured within the tolerance of that face's plane
  [[nodiscard]] double continued_fraction() const { return tested > 0 ? static_cast<double>(continued) / tested : 0.0; }
};

/// The image is cut into cells of `cell_px`; the part's footprint is the cells its facing samples
/// project into. Each cell outside the footprint and beside it (4-neighbourhood) is tested at its
/// centre pixel against the plane of the nearest facing sample of each footprint neighbour.
OutlineSupport outline_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                               const CameraIntrinsics& intrinsics, double tolerance, int cell_px);

}  // namespace binpick::recognition
