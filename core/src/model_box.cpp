// The tight oriented boundary box used by planning (paper §2: "a boundary box that covers the whole
// object"): smallest volume over a few candidate frames.
#include "binpick/core/model_extract.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace binpick {
namespace {

// Box of the points in the frame with orthonormal axes (columns of R, right-handed).
OrientedBox box_in_frame(const std::vector<Eigen::Vector3d>& pts, const Eigen::Matrix3d& R) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& p : pts) {
    const Eigen::Vector3d q = R.transpose() * p;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  OrientedBox box;
  box.X_AB.linear() = R;
  box.X_AB.translation() = R * (0.5 * (lo + hi));
  box.half_extents = 0.5 * (hi - lo);
  return box;
}

// A frame whose first axis is `a`; the other two from the min-area rectangle of the projection.
Eigen::Matrix3d frame_from_axis(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& a) {
  PlanarFeature slab;
  slab.normal_O = a.normalized();
  slab.offset = 0.0;
  fit_covering_rectangle(slab, pts);
  Eigen::Matrix3d R;
  R.col(0) = slab.rect_axis_u_O;
  R.col(1) = slab.rect_axis_v_O;
  R.col(2) = slab.normal_O;
  return R;
}

}  // namespace

OrientedBox tight_boundary_box(const TriangleMesh& mesh, const std::vector<PlanarFeature>& planes,
                               const std::vector<CylindricalFeature>& cylinders) {
  const std::vector<Eigen::Vector3d>& pts = mesh.vertices;
  if (pts.empty()) return {};
  std::vector<Eigen::Matrix3d> frames;
  frames.push_back(Eigen::Matrix3d::Identity());
  // Principal axes of the vertex cloud.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Matrix3d pca = es.eigenvectors();
  if (pca.determinant() < 0) pca.col(2) = -pca.col(2);
  frames.push_back(pca);
  for (int k = 0; k < 3; ++k) frames.push_back(frame_from_axis(pts, pca.col(k)));
  for (std::size_t i = 0; i < std::min<std::size_t>(planes.size(), 6); ++i)
    frames.push_back(frame_from_axis(pts, planes[i].normal_O));
  for (std::size_t i = 0; i < std::min<std::size_t>(cylinders.size(), 3); ++i)
    frames.push_back(frame_from_axis(pts, cylinders[i].axis_O));
  OrientedBox best;
  double best_v = std::numeric_limits<double>::infinity();
  for (const auto& R : frames) {
    const OrientedBox b = box_in_frame(pts, R);
    if (b.volume() < best_v * (1.0 - 1e-9)) {
      best_v = b.volume();
      best = b;
    }
  }
  return best;
}

}  // namespace binpick
