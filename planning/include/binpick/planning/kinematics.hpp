// Forward and inverse kinematics of the planning robot model (robot_model.hpp).
// Poses are in the robot base frame B (the root link) unless named otherwise.
#pragma once

#include "binpick/planning/robot_model.hpp"

#include <optional>
#include <vector>

namespace binpick::planning {

/// Pose of every link in B at joint state q (size dof()), indexed like RobotModel::links.
std::vector<Pose> link_poses(const RobotModel& robot, const std::vector<double>& q);

/// Pose of the tip link, of the flange F and of the gripper frame G in B.
Pose tip_pose(const RobotModel& robot, const std::vector<double>& q);
Pose flange_pose(const RobotModel& robot, const std::vector<double>& q);
Pose gripper_pose(const RobotModel& robot, const std::vector<double>& q);

struct IkParams {
  int max_iterations = 200;
  double position_tolerance = 1e-6;     ///< m
  double orientation_tolerance = 1e-5;  ///< rad
  double damping = 1e-3;                ///< damped least squares λ
};

/// Damped-least-squares IK of the gripper frame G to X_BG_target from `seed`, with every iterate
/// clamped to the joint limits. nullopt when it does not converge within the limits.
std::optional<std::vector<double>> solve_ik(const RobotModel& robot, const Pose& X_BG_target, const std::vector<double>& seed,
                                            const IkParams& params = {});

/// Every distinct solution found from a deterministic set of seeds spread over the joint ranges
/// (elbow/wrist branches), best first (closest to the middle of the joint ranges).
std::vector<std::vector<double>> solve_ik_branches(const RobotModel& robot, const Pose& X_BG_target, const IkParams& params = {});

/// IK from a deterministic set of seeds spread over the joint ranges; of the converged solutions
/// the one closest to the middle of the joint ranges (weighted, an elbow-up posture for arms like
/// the MH5) is returned.
std::optional<std::vector<double>> solve_ik_global(const RobotModel& robot, const Pose& X_BG_target, const IkParams& params = {});

/// True when every q_i lies in [lower_i, upper_i].
bool within_limits(const RobotModel& robot, const std::vector<double>& q, double tolerance = 1e-9);

}  // namespace binpick::planning
