// Projective point-to-plane ICP of model samples onto the depth image.
#include "depth_refine.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>

namespace binpick::recognition {

Pose refine_to_depth(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                     const DepthRefineParams& params, int* pairs) {
  Pose X = X_CO;
  int used = 0;
  const int iterations = std::max(1, params.iterations);
  for (int it = 0; it < iterations; ++it) {
    const double s = iterations == 1 ? 1.0 : static_cast<double>(it) / (iterations - 1);
    const double reach = params.start_distance + s * (params.end_distance - params.start_distance);
    const double reach2 = reach * reach;
    const Eigen::Matrix3d R = X.linear();
    const Eigen::Vector3d t = X.translation();
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    used = 0;
    for (std::size_t i = 0; i < samples.p_O.size(); ++i) {
      const Eigen::Vector3d p = R * samples.p_O[i] + t;
      const Eigen::Vector3d n = R * samples.n_O[i];
      if (p.z() <= 1e-3 || n.dot(p) >= 0.0) continue;  // behind the camera, or facing away
      const double uf = K.fx * p.x() / p.z() + K.cx, vf = K.fy * p.y() / p.z() + K.cy;
      if (!(uf > -0.5 && uf < depth.width - 0.5 && vf > -0.5 && vf < depth.height - 0.5)) continue;
      const int u = static_cast<int>(std::lround(uf)), v = static_cast<int>(std::lround(vf));
      const float z = depth.at(u, v);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d q((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
      if ((q - p).squaredNorm() > reach2) continue;
      // r(w, d) = n·(q - p - w × (p - t) - d): the turn w about the part's origin and the shift d
      // (camera frame) that close it. Turning about the part keeps turn and shift apart; turning
      // about the camera would make a small turn a large shift.
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = (p - t).cross(n);
      J.tail<3>() = n;
      const double r = n.dot(q - p);
      H.noalias() += J * J.transpose();
      g.noalias() += J * r;
      ++used;
    }
    if (used < 12) {
      if (it == 0) {
        if (pairs) *pairs = used;
        return X_CO;
      }
      break;
    }
    // A symmetric part (a turn about its axis moves nothing) leaves H singular: the damping keeps
    // such directions where they are instead of letting the solve send them anywhere.
    const double damping = 1e-6 * H.trace() / 6.0 + 1e-12;
    H.diagonal().array() += damping;
    const Eigen::Matrix<double, 6, 1> x = H.ldlt().solve(g);
    if (!x.allFinite()) break;
    const Eigen::Vector3d w = x.head<3>();
    const Eigen::Matrix3d dR =
        w.norm() > 1e-12 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    X.linear() = dR * R;
    X.translation() = t + x.tail<3>();
    if (x.norm() < 1e-6) break;
  }
  // Keep the rotation exactly orthonormal after the updates.
  const Eigen::Quaterniond q(X.linear());
  X.linear() = q.normalized().toRotationMatrix();
  if (pairs) *pairs = used;
  return X;
}

}  // namespace binpick::recognition
