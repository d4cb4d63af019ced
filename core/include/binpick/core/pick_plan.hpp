// Environment information (paper §5) and the pick plan that planning gives to execution (§6).
#pragma once

#include "binpick/core/geometry.hpp"

#include <string>
#include <vector>

namespace binpick {

enum class BoxKind { kReliable, kUncertain, kKnown, kBin };
const char* to_string(BoxKind kind);

/// One box of the environment information, in the world frame.
struct EnvironmentBox {
  OrientedBox box_W;
  BoxKind kind = BoxKind::kReliable;
  int source = -1;  ///< detected index (reliable), possible index (uncertain), object id (known)
};

struct Environment {
  std::vector<EnvironmentBox> boxes;
};

/// One sample of the motion: gripper pose, joint state (empty when the arm is off) and the arm
/// link boxes at that state (world frame) so execution can sweep them without kinematics.
struct Waypoint {
  Pose X_WG = Pose::Identity();
  std::vector<double> q;
  std::vector<OrientedBox> arm_boxes_W;
};

/// Why a candidate was rejected: what collided with what, and where on the line.
struct Rejection {
  int candidate = -1;  ///< detected index
  std::string reason;  ///< "collision", "no-ik", "joint-limit", "no-grasp", "opening"
  std::string part;    ///< "palm", "finger", "link_3", ...
  BoxKind hit_kind = BoxKind::kReliable;
  int hit_source = -1;
  double at_fraction = 0.0;  ///< 0 = start of approach, 1 = grasp pose, >1 lift
  std::string detail;
};

struct PickPlan {
  bool found = false;
  int target = -1;  ///< detected index
  Pose X_WG_grasp = Pose::Identity();
  double jaw_opening = 0.0;
  std::vector<Waypoint> approach;  ///< from above down to the grasp pose (last = grasp)
  std::vector<Waypoint> lift;      ///< from the grasp pose up
  std::vector<Rejection> rejected;
};

}  // namespace binpick
