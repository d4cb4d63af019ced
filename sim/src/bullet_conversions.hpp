// Conversions between the project's Eigen value types and Bullet's (internal to sim/; Bullet never
// appears in a public header). Bullet here is the single-precision build, hence the casts.
#pragma once

#include "binpick/core/geometry.hpp"

#include <LinearMath/btTransform.h>
#include <LinearMath/btVector3.h>

namespace binpick::sim_detail {

inline btVector3 to_bt(const Eigen::Vector3d& v) {
  return {static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()), static_cast<btScalar>(v.z())};
}

inline Eigen::Vector3d to_eigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

inline btTransform to_bt(const Pose& X) {
  const Eigen::Matrix3d& R = X.linear();
  btMatrix3x3 basis(static_cast<btScalar>(R(0, 0)), static_cast<btScalar>(R(0, 1)), static_cast<btScalar>(R(0, 2)),
                    static_cast<btScalar>(R(1, 0)), static_cast<btScalar>(R(1, 1)), static_cast<btScalar>(R(1, 2)),
                    static_cast<btScalar>(R(2, 0)), static_cast<btScalar>(R(2, 1)), static_cast<btScalar>(R(2, 2)));
  // Re-orthonormalise through a quaternion: a float-rounded matrix drifts otherwise.
  btQuaternion q;
  basis.getRotation(q);
  q.normalize();
  return btTransform(q, to_bt(Eigen::Vector3d(X.translation())));
}

inline Pose to_eigen(const btTransform& T) {
  const btQuaternion q = T.getRotation();
  Eigen::Quaterniond qe(q.w(), q.x(), q.y(), q.z());
  qe.normalize();
  Pose X = Pose::Identity();
  X.linear() = qe.toRotationMatrix();
  X.translation() = to_eigen(T.getOrigin());
  return X;
}

}  // namespace binpick::sim_detail
