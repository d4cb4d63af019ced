#include "binpick/core/geometry.hpp"

#include <cmath>
#include <sstream>

namespace binpick {

bool OrientedBox::contains(const Eigen::Vector3d& p_A, double tolerance) const {
  const Eigen::Vector3d p_B = X_AB.inverse() * p_A;
  return (p_B.cwiseAbs().array() <= (half_extents.array() + tolerance)).all();
}

Pose pose_from_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = xyz;
  return X;
}

double rotation_angle_between(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = std::clamp(((R_a.transpose() * R_b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(a).normalized();
}

std::string to_string(const Pose& X) {
  const Eigen::AngleAxisd aa(X.linear());
  const Eigen::Vector3d rv = aa.angle() * aa.axis();
  std::ostringstream os;
  os.precision(5);
  os << "[" << X.translation().x() << " " << X.translation().y() << " " << X.translation().z() << " | "
     << rv.x() << " " << rv.y() << " " << rv.z() << "]";
  return os.str();
}

bool is_valid_pose(const Pose& X, double tol) {
  if (!X.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = X.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tol && R.determinant() > 0;
}

}  // namespace binpick
