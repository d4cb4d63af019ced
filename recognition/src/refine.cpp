// Plane-to-plane pose refinement and depth-image verification.
#include "refine.hpp"

#include "pairs.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace binpick::recognition {

Pose refine_pose(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO, const RecognitionParams& params,
                 int* matched) {
  Pose X = X_CO;
  int count = 0;
  const double cos_tol = std::cos(params.pair_angle_tol);
  double reach = 0.0;  // farthest a matching patch centroid can lie from the object origin
  // Unit normals once per call (the same values normalized() gives inside the loops, where they
  // cost a square root per scene-model plane pair).
  const std::size_t M = model.planes.size();
  std::vector<Eigen::Vector3d> n_O(M);
  for (std::size_t f = 0; f < M; ++f) {
    const auto& mp = model.planes[f];
    n_O[f] = mp.normal_O.normalized();
    reach = std::max(reach, mp.rect_center_O.norm() + std::hypot(mp.rect_half_u, mp.rect_half_v) + 2.0 * params.cluster_radius +
                                params.conflict_tolerance);
  }
  std::vector<Eigen::Vector3d> n_C(scene.planes.size());
  for (std::size_t k = 0; k < scene.planes.size(); ++k) n_C[k] = scene.planes[k].normal_C.normalized();
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Matrix3d R = X.linear();
    const Eigen::Vector3d t = X.translation();
    struct Match {
      const ScenePlane* s;
      const PlanarFeature* m;
      double w;
      const Eigen::Vector3d* n_s;  // unit normals of the scene and the model plane
      const Eigen::Vector3d* n_m;
    };
    std::vector<Match> matches;
    for (std::size_t k = 0; k < scene.planes.size(); ++k) {
      const ScenePlane& sp = scene.planes[k];
      // In the object frame once per patch; patches beyond every face's reach are skipped.
      const Eigen::Vector3d c_O = R.transpose() * (sp.centroid_C - t);
      if (c_O.squaredNorm() > reach * reach) continue;
      const Eigen::Vector3d n_sO = R.transpose() * n_C[k];
      const PlanarFeature* best = nullptr;
      std::size_t best_f = 0;
      double best_d = params.conflict_tolerance;
      for (std::size_t f = 0; f < M; ++f) {
        const auto& mp = model.planes[f];
        if (mp.ignore) continue;
        if (n_O[f].dot(n_sO) < cos_tol) continue;
        const double d = std::abs(n_O[f].dot(c_O) - mp.offset);
        const Eigen::Vector3d q = c_O - mp.rect_center_O;
        if (std::abs(q.dot(mp.rect_axis_u_O)) > mp.rect_half_u + params.cluster_radius ||
            std::abs(q.dot(mp.rect_axis_v_O)) > mp.rect_half_v + params.cluster_radius)
          continue;
        if (d < best_d) {
          best_d = d;
          best = &mp;
          best_f = f;
        }
      }
      if (best) matches.push_back({&sp, best, std::max(sp.area, 1e-6), &n_C[k], &n_O[best_f]});
    }
    count = static_cast<int>(matches.size());
    if (matches.empty()) break;
    // Rotation: Wahba on normals, only when they span at least two directions.
    Eigen::Matrix3d W = Eigen::Matrix3d::Zero();
    double wsum = 0.0;
    for (const auto& m : matches) {
      W += m.w * *m.n_s * m.n_m->transpose();
      wsum += m.w;
    }
    Eigen::Matrix3d R_new = R;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(W * W.transpose() / (wsum * wsum));
    if (es.eigenvalues()[1] > 1e-3) R_new = nearest_rotation(W + 1e-3 * wsum * R);
    // Translation: n_C·t = n_C·c_C - offset_O·(n_C·R n_O).
    Eigen::Matrix3d AtA = 1e-4 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d Atb = 1e-4 * t;
    for (const auto& m : matches) {
      const Eigen::Vector3d& n = *m.n_s;
      const double b = n.dot(m.s->centroid_C) - m.m->offset * n.dot(R_new * *m.n_m);
      AtA += n * n.transpose();
      Atb += n * b;
    }
    X.linear() = R_new;
    X.translation() = AtA.ldlt().solve(Atb);
  }
  if (matched) *matched = count;
  return X;
}

double see_through_fraction(const ObjectModel& model, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                            double margin, int* samples) {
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
