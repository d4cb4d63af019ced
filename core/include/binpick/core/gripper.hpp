// Parallel-jaw gripper geometry and grip shared by planning (collision checks) and sim (execution).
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
  // Physical execution (ExecutionMode::kPhysical): each finger closes at closing_speed until it
  // touches something or meets the other at the centre; a part touched by both is held with
  // grip_force per finger, so friction holds at most 2 · finger_friction · grip_force along the pads.
  /// N, normal force of each finger on the part. 100 N: the project casting (1.3 kg, its centre
  /// of mass ~3 cm from the grasp axis) twists about the jaw axis with up to ~0.55 N m while the hand
  /// accelerates, which pads of ~1 cm mean patch radius hold from ~70 N.
  double grip_force = 100.0;
  double finger_friction = 0.5;  ///< friction coefficient between finger pads and parts
  double closing_speed = 0.1;    ///< m/s of each finger
};

/// Palm and finger boxes in frame G for a given opening (inner distance between fingers).
/// Order: palm, finger -y, finger +y. Fingertips end at z_G = finger_reach (past the grasp centre
/// so the fingers enclose the contacts).
std::vector<OrientedBox> gripper_boxes_G(const GripperModel& gripper, double opening);

}  // namespace binpick
