// Shared helpers for the render tests: a camera looking down at the bin and sensor settings with
// exactly one effect switched on.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/scene.hpp"

namespace binpick::test {

inline CameraIntrinsics default_intrinsics() { return CameraIntrinsics{}; }  // 640x480, f = 1000

/// Every effect off (what the ideal preset must be), so a test can switch on only what it measures.
inline SensorParams all_effects_off() {
  SensorParams p;
  p.preset = SensorPreset::kIdeal;
  p.shadow = false;
  p.grazing_dropout = false;
  p.axial_noise = false;
  p.nguyen_model = false;
  p.lateral_noise = false;
  p.quantization = false;
  p.edge_holes = false;
  p.specular = false;
  p.outlier_rate = 0.0;
  return p;
}

/// Camera 1 m above the floor centre looking straight down (image x = world x).
inline Pose camera_above(double height = 1.0) { return camera_pose_looking_down({0.0, 0.0, height}); }

}  // namespace binpick::test
