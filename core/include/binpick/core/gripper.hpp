// Parallel-jaw gripper geometry shared by planning (collision checks) and sim (execution).
// Gripper frame G: origin at the grasp centre between the fingertips, z_G = approach direction
// (the gripper moves along +z_G towards the object), y_G = jaw closing axis.
#pragma once

#include "binpick/core/geometry.hpp"

#include <vector>

namespace binpick {

struct GripperModel {
  Eigen::Vector3d palm_half_extents{0.025, 0.055, 0.015};   ///< palm box, above the fingers (fits between castings)
  Eigen::Vector3d finger_half_extents{0.01, 0.006, 0.035};  ///< each finger box
  double max_opening = 0.16;                                ///< m, inner distance between the fingers fully open
  /// m, how far the fingertips reach past the grasp centre along the approach (z_G). Longer
  /// fingers enclose more of the part, and sweep more of what lies beside and below it.
  double finger_reach = 0.005;
  double capture_along_jaw = 0.01;   ///< tolerance of the target centre along y_G (m)
  double capture_across_jaw = 0.01;  ///< tolerance across the jaw axis (m)
  double capture_angle = 0.26;       ///< rad, tolerance of jaw axis vs grasp axis
};

/// Palm and finger boxes in frame G for a given opening (inner distance between fingers).
/// Order: palm, finger -y, finger +y. Fingertips end at z_G = finger_reach (past the grasp centre
/// so the fingers enclose the contacts).
std::vector<OrientedBox> gripper_boxes_G(const GripperModel& gripper, double opening);

}  // namespace binpick
