#include "binpick/core/gripper.hpp"

namespace binpick {

std::vector<OrientedBox> gripper_boxes_G(const GripperModel& gripper, double opening) {
  const Eigen::Vector3d& f = gripper.finger_half_extents;
  const Eigen::Vector3d& p = gripper.palm_half_extents;
  // The palm sits on top of the fingers (towards -z_G, away from the object).
  const double tip_z = gripper.finger_reach;
  const double finger_center_z = tip_z - f.z();
  const double half_gap = 0.5 * opening;
  std::vector<OrientedBox> boxes(3);
  boxes[0].X_AB = Pose::Identity();
  boxes[0].X_AB.translation() = Eigen::Vector3d(0, 0, tip_z - 2 * f.z() - p.z());
  boxes[0].half_extents = p;
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? -1.0 : 1.0;
    boxes[1 + side].X_AB = Pose::Identity();
    boxes[1 + side].X_AB.translation() = Eigen::Vector3d(0, s * (half_gap + f.y()), finger_center_z);
    boxes[1 + side].half_extents = f;
  }
  return boxes;
}

}  // namespace binpick
