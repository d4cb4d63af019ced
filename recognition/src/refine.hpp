// Beyond the paper (DESIGN.md §6.7): pose refinement by plane-to-plane alignment of every scene
// patch that agrees with a model face, and verification of detections against the depth image.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/features.hpp"

namespace binpick::recognition {

/// Re-estimates X_CO from every scene plane whose normal (within pair_angle_tol), offset (within
/// conflict_tolerance) and centre (inside the face rectangle, within cluster_radius) agree with a
/// non-ignored model face under X_CO: rotation by area-weighted alignment of the normals (kept
/// when fewer than two independent normals agree), translation by least squares on the offsets,
/// pulled weakly to the input along unconstrained directions. Two passes. `matched` receives the
/// number of agreeing planes.
Pose refine_pose(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO, const RecognitionParams& params,
                 int* matched = nullptr);

/// Depth consistency: points sampled on the model's triangles that face the camera under X_CO and
/// project into the image; returns the fraction of those with a valid depth whose measured depth
/// is farther than predicted by more than `margin` m (the sensor sees through where the object
/// would be). `samples` receives the number of such points compared.
double see_through_fraction(const ObjectModel& model, const Pose& X_CO, const DepthImage& depth,
                            const CameraIntrinsics& intrinsics, double margin, int* samples = nullptr);

}  // namespace binpick::recognition
