// Pose refinement against the range image (beyond the paper): point-to-plane ICP of a posed model's
// surface samples onto the measured points they project to. Poses from point-pair votes are only as
// exact as the votes' bins (12 degrees, a few mm); this brings them onto the measured surface.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/geometry.hpp"
#include "verify.hpp"

namespace binpick::recognition {

struct DepthRefineParams {
  int iterations = 10;
  double start_distance = 0.01;  ///< m: pairs farther apart are left out in the first iteration ...
  double end_distance = 0.003;   ///< ... shrinking to this in the last
};

/// Each iteration pairs every sample that faces the camera inside the image with the measured point
/// at its pixel, and solves the linearized point-to-plane least squares (the sample's normal) for a
/// small turn and shift; pairs beyond the iteration's distance (other objects in front, the floor
/// behind) are left out. Returns the refined pose (X_CO unchanged when fewer than 12 pairs remain).
/// `pairs`, when given, receives the number of pairs of the last iteration.
Pose refine_to_depth(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                     const DepthRefineParams& params = {}, int* pairs = nullptr);

}  // namespace binpick::recognition
