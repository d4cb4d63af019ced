// Forward kinematics by chaining segment transforms; IK by damped least squares on the 6-D
// gripper-pose error with joint-limit clamping (small chains: a 6x6 solve per iteration).
#include "binpick/planning/kinematics.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace binpick::planning {
namespace {

Pose joint_motion(const ChainSegment& s, double q) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::AngleAxisd(q, s.axis_J).toRotationMatrix();
  return X;
}

Eigen::Vector3d rotation_error(const Eigen::Matrix3d& R_target, const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R_target * R.transpose());
  return aa.angle() * aa.axis();
}

}  // namespace

std::vector<Pose> link_poses(const RobotModel& robot, const std::vector<double>& q) {
  std::vector<Pose> X_BL(robot.links.size(), Pose::Identity());
  Pose X = Pose::Identity();
  int parent = 0;
  std::size_t qi = 0;
  for (const ChainSegment& s : robot.segments) {
    X = X_BL[parent] * s.X_PJ;
    if (s.movable) X = X * joint_motion(s, q.at(qi++));
    X_BL[s.child_link] = X;
    parent = s.child_link;
  }
  return X_BL;
}

Pose tip_pose(const RobotModel& robot, const std::vector<double>& q) { return link_poses(robot, q).back(); }
Pose flange_pose(const RobotModel& robot, const std::vector<double>& q) { return tip_pose(robot, q) * robot.X_TipF; }
Pose gripper_pose(const RobotModel& robot, const std::vector<double>& q) { return flange_pose(robot, q) * robot.X_FG; }

bool within_limits(const RobotModel& robot, const std::vector<double>& q, double tolerance) {
  std::size_t i = 0;
  for (const ChainSegment& s : robot.segments) {
    if (!s.movable) continue;
    if (i >= q.size() || q[i] < s.lower - tolerance || q[i] > s.upper + tolerance) return false;
    ++i;
  }
  return i == q.size();
}

std::optional<std::vector<double>> solve_ik(const RobotModel& robot, const Pose& X_BG_target, const std::vector<double>& seed,
                                            const IkParams& params) {
  const int n = robot.dof();
  const std::vector<double> lo = robot.lower_limits();
  const std::vector<double> hi = robot.upper_limits();
  std::vector<double> q = seed;
  q.resize(n, 0.0);
  for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i], lo[i], hi[i]);
  const Pose X_tipG = robot.X_TipF * robot.X_FG;

  Eigen::MatrixXd J(6, n);
  for (int iter = 0; iter < params.max_iterations; ++iter) {
    // Forward pass keeping each movable joint's world axis and origin for the geometric Jacobian.
    std::vector<Pose> X_BL(robot.links.size(), Pose::Identity());
    std::vector<Eigen::Vector3d> axis(n), origin(n);
    int parent = 0;
    int qi = 0;
    for (const ChainSegment& s : robot.segments) {
      Pose X = X_BL[parent] * s.X_PJ;
      if (s.movable) {
        axis[qi] = X.linear() * s.axis_J;
        origin[qi] = X.translation();
        X = X * joint_motion(s, q[qi]);
        ++qi;
      }
      X_BL[s.child_link] = X;
      parent = s.child_link;
    }
    const Pose X_BG = X_BL.back() * X_tipG;
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = X_BG_target.translation() - X_BG.translation();
    e.tail<3>() = rotation_error(X_BG_target.linear(), X_BG.linear());
    if (e.head<3>().norm() < params.position_tolerance && e.tail<3>().norm() < params.orientation_tolerance) return q;
    for (int i = 0; i < n; ++i) {
      J.block<3, 1>(0, i) = axis[i].cross(X_BG.translation() - origin[i]);
      J.block<3, 1>(3, i) = axis[i];
    }
    // Damping grows with the error so a far seed takes safe steps and a near one converges fast.
    const double lambda = params.damping + 0.1 * std::min(1.0, e.norm());
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
    const double step_limit = 0.5;  // rad per iteration: keeps the linearization valid
    const double scale = std::min(1.0, step_limit / std::max(1e-12, dq.cwiseAbs().maxCoeff()));
    for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i] + scale * dq[i], lo[i], hi[i]);
  }
  return std::nullopt;
}

std::vector<std::vector<double>> solve_ik_branches(const RobotModel& robot, const Pose& X_BG_target, const IkParams& params) {
  const int n = robot.dof();
  const std::vector<double> lo = robot.lower_limits();
  const std::vector<double> hi = robot.upper_limits();
  std::vector<double> mid(n), span(n);
  for (int i = 0; i < n; ++i) {
    mid[i] = std::clamp(0.0, lo[i], hi[i]);
    span[i] = hi[i] - lo[i];
  }
  // Beyond the sum of the link lengths after the first movable joint nothing can reach: say so
  // without running every seed to its iteration limit.
  {
    double reach = (robot.X_TipF * robot.X_FG).translation().norm();
    Pose X_BJ1 = Pose::Identity();
    bool first = true;
    for (const ChainSegment& s : robot.segments) {
      if (first) {
        X_BJ1 = X_BJ1 * s.X_PJ;
        if (s.movable) first = false;
        continue;
      }
      reach += s.X_PJ.translation().norm();
    }
    if ((X_BG_target.translation() - X_BJ1.translation()).norm() > reach + 1e-9) return {};
  }
  // Seeds: base yaw towards the target (the first joint of an industrial arm is vertical), and a
  // low-discrepancy spread of the remaining joints over the middle half of their ranges.
  const Eigen::Vector3d p = X_BG_target.translation();
  const double yaw = std::atan2(p.y(), p.x());
  const double frac[] = {0.5, 0.25, 0.75, 0.375, 0.625, 0.125, 0.875};
  std::vector<std::pair<double, std::vector<double>>> found;
  for (int k = 0; k < 14; ++k) {
    std::vector<double> seed(n);
    for (int i = 0; i < n; ++i) {
      const double f = frac[(k * (i + 1) + i) % 7];
      seed[i] = k == 0 ? mid[i] : std::clamp(mid[i] + (f - 0.5) * std::min(span[i], 2 * M_PI) * 0.5, lo[i], hi[i]);
    }
    if (n > 0 && k % 2 == 0) seed[0] = std::clamp(yaw, lo[0], hi[0]);
    auto q = solve_ik(robot, X_BG_target, seed, params);
    if (!q) continue;
    const bool known = std::any_of(found.begin(), found.end(), [&](const auto& f) {
      for (int i = 0; i < n; ++i)
        if (std::abs(f.second[i] - (*q)[i]) > 1e-3) return false;
      return true;
    });
    if (known) continue;
    double cost = 0.0;
    for (int i = 0; i < n; ++i) cost += std::pow(((*q)[i] - 0.5 * (lo[i] + hi[i])) / std::max(1e-6, span[i]), 2);
    found.emplace_back(cost, *q);
  }
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::vector<double>> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::optional<std::vector<double>> solve_ik_global(const RobotModel& robot, const Pose& X_BG_target, const IkParams& params) {
  auto all = solve_ik_branches(robot, X_BG_target, params);
  if (all.empty()) return std::nullopt;
  return all.front();
}

}  // namespace binpick::planning
