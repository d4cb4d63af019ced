#include "binpick/sim/grasp_capture.hpp"

#include <Eigen/Geometry>

#include <cmath>

namespace binpick::sim {

namespace {

void consider(const GraspPoint& g, int index, const Eigen::Matrix3d& R_sym, const Eigen::Vector3d& symmetry_center_O,
              const Pose& X_GO, double jaw_opening, const GripperModel& gripper, CaptureResult& best) {
  // Symmetries rotate about the model's symmetry centre, not its origin.
  const Eigen::Vector3d c_G = X_GO * (R_sym * (g.center_O() - symmetry_center_O) + symmetry_center_O);
  const Eigen::Vector3d axis_G = X_GO.linear() * (R_sym * (g.contact_b_O - g.contact_a_O));
  const double width = axis_G.norm();
  CaptureResult r;
  r.grasp = index;
  r.along_jaw = std::abs(c_G.y());
  r.across_jaw = std::hypot(c_G.x(), c_G.z());
  r.angle = width > 0.0 ? std::acos(std::min(1.0, std::abs(axis_G.y()) / width)) : 0.0;
  r.contact_width = width;
  r.captured = r.along_jaw <= gripper.capture_along_jaw && r.across_jaw <= gripper.capture_across_jaw &&
               r.angle <= gripper.capture_angle && width <= jaw_opening;
  r.score = r.along_jaw / gripper.capture_along_jaw + r.across_jaw / gripper.capture_across_jaw + r.angle / gripper.capture_angle;
  // A captured grasp always beats an uncaptured one; among equals the lower score wins.
  if ((r.captured && !best.captured) || (r.captured == best.captured && r.score < best.score)) best = r;
}

}  // namespace

CaptureResult evaluate_capture(const ObjectModel& model, const Pose& X_WO, const Pose& X_WG, double jaw_opening,
                               const GripperModel& gripper) {
  CaptureResult best;
  const Pose X_GO = X_WG.inverse() * X_WO;
  std::vector<Eigen::Matrix3d> symmetries = model.symmetries;
  if (symmetries.empty()) symmetries.push_back(Eigen::Matrix3d::Identity());
  const bool continuous = model.continuous_symmetry_axis_O.squaredNorm() > 0.0;
  const int samples = continuous ? 180 : 1;
  for (int s = 0; s < samples; ++s) {
    const Eigen::Matrix3d R_cont =
        continuous ? Eigen::AngleAxisd(2.0 * M_PI * s / samples, model.continuous_symmetry_axis_O.normalized()).toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
    for (const auto& R_sym : symmetries) {
      for (std::size_t i = 0; i < model.grasps.size(); ++i)
        consider(model.grasps[i], static_cast<int>(i), R_cont * R_sym, model.symmetry_center_O, X_GO, jaw_opening, gripper, best);
    }
  }
  return best;
}

}  // namespace binpick::sim
