// Plane-to-plane pose refinement and depth-image verification.
#include "binpick/recognition/refine.hpp"

#include "binpick/recognition/pairs.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace binpick::recognition {

Pose refine_pose(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO,
                 const RecognitionParams& params, int* matched) {
  Pose X = X_CO;
  int count = 0;
  const double cos_tol = std::cos(params.pair_angle_tol);
  double reach = 0.0;  // farthest a matching patch centroid can lie from the object origin
  for (const auto& mp : model.planes)
    reach = std::max(reach, mp.rect_center_O.norm() + std::hypot(mp.rect_half_u, mp.rect_half_v) + 2.0 * params.cluster_radius +
                                params.conflict_tolerance);
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Matrix3d R = X.linear();
    const Eigen::Vector3d t = X.translation();
    struct Match {
      const ScenePlane* s;
      const PlanarFeature* m;
      double w;
    };
    std::vector<Match> matches;
    for (const auto& sp : scene.planes) {
      // In the object frame once per patch; patches beyond every face's reach are skipped.
      const Eigen::Vector3d c_O = R.transpose() * (sp.centroid_C - t);
      if (c_O.squaredNorm() > reach * reach) continue;
      const Eigen::Vector3d n_sO = R.transpose() * sp.normal_C.normalized();
      const PlanarFeature* best = nullptr;
      double best_d = params.conflict_tolerance;
      for (const auto& mp : model.planes) {
        if (mp.ignore) continue;
        if (mp.normal_O.normalized().dot(n_sO) < cos_tol) continue;
        const double d = std::abs(mp.normal_O.normalized().dot(c_O) - mp.offset);
        const Eigen::Vector3d q = c_O - mp.rect_center_O;
        if (std::abs(q.dot(mp.rect_axis_u_O)) > mp.rect_half_u + params.cluster_radius ||
            std::abs(q.dot(mp.rect_axis_v_O)) > mp.rect_half_v + params.cluster_radius)
          continue;
        if (d < best_d) {
          best_d = d;
          best = &mp;
        }
      }
      if (best) matches.push_back({&sp, best, std::max(sp.area, 1e-6)});
    }
    count = static_cast<int>(matches.size());
    if (matches.empty()) break;
    // Rotation: Wahba on normals, only when they span at least two directions.
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    double wsum = 0.0;
    for (const auto& m : matches) {
      M += m.w * m.s->normal_C.normalized() * m.m->normal_O.normalized().transpose();
      wsum += m.w;
    }
    Eigen::Matrix3d R_new = R;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M * M.transpose() / (wsum * wsum));
    if (es.eigenvalues()[1] > 1e-3) R_new = nearest_rotation(M + 1e-3 * wsum * R);
    // Translation: n_C·t = n_C·c_C - offset_O·(n_C·R n_O).
    Eigen::Matrix3d AtA = 1e-4 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d Atb = 1e-4 * t;
    for (const auto& m : matches) {
      const Eigen::Vector3d n = m.s->normal_C.normalized();
      const double b = n.dot(m.s->centroid_C) - m.m->offset * n.dot(R_new * m.m->normal_O.normalized());
      AtA += n * n.transpose();
      Atb += n * b;
    }
    X.linear() = R_new;
    X.translation() = AtA.ldlt().solve(Atb);
  }
  if (matched) *matched = count;
  return X;
}

double see_through_fraction(const ObjectModel& model, const Pose& X_CO, const DepthImage& depth,
                            const CameraIntrinsics& K, double margin, int* samples) {
  int compared = 0, through = 0;
  const auto& mesh = model.mesh;
  // Barycentric sample pattern: centroid and points towards each corner.
  static const double kBary[4][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.6, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.2, 0.6}};
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Eigen::Vector3i tri = mesh.triangles[f];
    const Eigen::Vector3d a = X_CO * mesh.vertices[tri[0]], b = X_CO * mesh.vertices[tri[1]], c = X_CO * mesh.vertices[tri[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.squaredNorm() < 1e-16) continue;
    const Eigen::Vector3d centre = (a + b + c) / 3.0;
    if (n.dot(centre) >= 0.0) continue;  // faces away from the camera
    for (const auto& w : kBary) {
      const Eigen::Vector3d p = w[0] * a + w[1] * b + w[2] * c;
      if (p.z() <= 0.0) continue;
      const Eigen::Vector2d uv = K.project(p);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= depth.width || v >= depth.height || !depth.valid(u, v)) continue;
      ++compared;
      if (depth.at(u, v) > p.z() + margin) ++through;
    }
  }
  if (samples) *samples = compared;
  return compared > 0 ? static_cast<double>(through) / compared : 0.0;
}

}  // namespace binpick::recognition
