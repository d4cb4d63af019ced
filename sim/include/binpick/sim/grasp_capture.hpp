// Whether a closing parallel jaw captures an object: the ground-truth test used by pick execution
// (the grasp centre within the jaws' tolerances along/across the jaw axis, the axis within an angle).
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/core/object_model.hpp"

namespace binpick::sim {

struct CaptureResult {
  bool captured = false;
  int grasp = -1;                                          ///< index into model.grasps of the best grasp (also when not captured)
  double along_jaw = 0.0;                                  ///< |offset of the grasp centre along y_G| (m)
  double across_jaw = 0.0;                                 ///< offset of the grasp centre orthogonal to y_G (m)
  double angle = 0.0;                                      ///< rad between the grasp's contact axis and y_G (sign-free)
  double contact_width = 0.0;                              ///< distance between the contacts (m), must fit the jaw opening
  double score = std::numeric_limits<double>::infinity();  ///< sum of errors / tolerances (lower = better)
};

/// Best grasp of `model` at X_WO for a gripper at X_WG opened to `jaw_opening`, over every
/// grasp and every symmetry (discrete rotations; a continuous symmetry axis is sampled every 2°).
/// captured = every error within the gripper's capture tolerances and the contacts fit the opening.
CaptureResult evaluate_capture(const ObjectModel& model, const Pose& X_WO, const Pose& X_WG, double jaw_opening,
                               const GripperModel& gripper);

}  // namespace binpick::sim
