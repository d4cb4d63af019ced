// Dot voting (paper §4): scene pair × ordered model pair -> type, angle and size checks -> the
// finite set of rotations the match fixes. Planes fix a direction with sign (normals point to the
// camera / outward); a cylinder axis has no sign, hence two candidates per cylinder.
#include "pairs.hpp"

#include <algorithm>
#include <cmath>

namespace binpick::recognition {

namespace {

constexpr double kMinPairAngle = 0.15;  // rad: nearly parallel directions cannot fix a rotation
constexpr double kSizeSlack = 0.003;    // m: patch extents may exceed the face by this much

struct SceneItem {
  SceneRef ref;
  Eigen::Vector3d dir;     // plane normal (to the camera) or cylinder axis (sign arbitrary)
  Eigen::Vector3d center;  // for the spatial-consistency check
};

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.dot(b), -1.0, 1.0)); }

bool plane_fits(const ScenePlane& s, const PlanarFeature& m, double tol) {
  if (s.area > tol * m.area + kSizeSlack * kSizeSlack * 4.0) return false;
  const double s_big = std::max(s.rect_half_u, s.rect_half_v), s_small = std::min(s.rect_half_u, s.rect_half_v);
  const double m_big = std::max(m.rect_half_u, m.rect_half_v), m_small = std::min(m.rect_half_u, m.rect_half_v);
  return s_big <= tol * m_big + kSizeSlack && s_small <= tol * m_small + kSizeSlack;
}

bool cylinder_fits(const SceneCylinder& s, const CylindricalFeature& m, double tol) {
  if (s.radius > 0.0 && std::abs(s.radius - m.radius) > std::max(0.25 * m.radius, 0.002)) return false;
  return s.half_length <= tol * m.half_length + kSizeSlack;
}

// Two votes of one scene pair with the same orientation are the same hypothesis only when the
// model features correspond under the symmetry relating them (parallel faces at different offsets
// give the same rotation but a different position, so both are kept).
bool same_features_up_to_symmetry(const ObjectModel& model, const Vote& o, const Vote& v) {
  const Eigen::Matrix3d S = o.R_CO.transpose() * v.R_CO;
  for (int k = 0; k < 2; ++k) {
    const FeatureRef& fo = o.model_feature[k];
    const FeatureRef& fv = v.model_feature[k];
    if (fo.type == FeatureType::kPlane) {
      if (std::abs(model.planes[fo.index].offset - model.planes[fv.index].offset) > 1e-3) return false;
    } else {
      const auto& co = model.cylinders[fo.index];
      const auto& cv = model.cylinders[fv.index];
      if (std::abs(co.radius - cv.radius) > 1e-3 || (S * cv.center_O - co.center_O).norm() > 1e-3) return false;
    }
  }
  return true;
}

}  // namespace

std::vector<Vote> match_pairs(const ObjectModel& model, int model_index, const SceneFeatures& scene,
                              const RecognitionParams& params, PairMatchCounts& counts) {
  std::vector<Vote> votes;
  std::vector<SceneItem> items;
  for (std::size_t i = 0; i < scene.planes.size(); ++i)
    items.push_back(
        {{FeatureType::kPlane, static_cast<int>(i)}, scene.planes[i].normal_C.normalized(), scene.planes[i].centroid_C});
  if (params.cylinders)
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i)
      items.push_back(
          {{FeatureType::kCylinder, static_cast<int>(i)}, scene.cylinders[i].axis_C.normalized(), scene.cylinders[i].center_C});
  const long long n = static_cast<long long>(items.size());
  counts.scene_pairs = n * (n - 1) / 2;

  // Ordered model pairs by type combination, with directions resolved once.
  const std::vector<FeaturePair> pairs = model.pairs.empty() ? make_feature_pairs(model) : model.pairs;
  auto model_dir = [&](const FeatureRef& r) -> Eigen::Vector3d {
    return r.type == FeatureType::kPlane ? model.planes[r.index].normal_O.normalized()
                                         : model.cylinders[r.index].axis_O.normalized();
  };
  auto model_ignored = [&](const FeatureRef& r) {
    return r.type == FeatureType::kPlane ? model.planes[r.index].ignore : model.cylinders[r.index].ignore;
  };
  std::vector<FeaturePair> by_type[2][2];
  for (const auto& p : pairs) {
    if (model_ignored(p.first) || model_ignored(p.second)) continue;
    by_type[static_cast<int>(p.first.type)][static_cast<int>(p.second.type)].push_back(p);
  }

  // Size compatibility, once per (scene feature, model feature).
  auto fits = [&](const SceneRef& s, const FeatureRef& m) {
    if (s.type == FeatureType::kPlane) return plane_fits(scene.planes[s.index], model.planes[m.index], params.size_tolerance);
    return cylinder_fits(scene.cylinders[s.index], model.cylinders[m.index], params.size_tolerance);
  };
  const int np = static_cast<int>(model.planes.size()), nc = static_cast<int>(model.cylinders.size());
  std::vector<std::vector<char>> fit_table(items.size(), std::vector<char>(np + nc, 0));
  for (std::size_t i = 0; i < items.size(); ++i)
    for (int m = 0; m < np + nc; ++m) {
      const FeatureRef r = m < np ? FeatureRef{FeatureType::kPlane, m} : FeatureRef{FeatureType::kCylinder, m - np};
      if (r.type != items[i].ref.type) continue;
      fit_table[i][m] = fits(items[i].ref, r) ? 1 : 0;
    }
  auto fit_index = [&](const FeatureRef& r) { return r.type == FeatureType::kPlane ? r.index : np + r.index; };

  double diameter = model.diameter;
  if (diameter <= 0.0) diameter = 2.0 * model.boundary_box.half_extents.norm();
  const double max_distance = params.max_pair_distance > 0.0 ? params.max_pair_distance : diameter + 0.005;
  const double tol = params.pair_angle_tol;

  std::vector<Vote> pair_votes;
  for (long long i = 0; i < n; ++i) {
    for (long long j = i + 1; j < n; ++j) {
      const SceneItem& a = items[i];
      const SceneItem& b = items[j];
      if ((a.center - b.center).norm() > max_distance) {
        ++counts.far_pairs;
        continue;
      }
      const auto& candidates = by_type[static_cast<int>(a.ref.type)][static_cast<int>(b.ref.type)];
      counts.comparisons += static_cast<long long>(candidates.size());
      if (candidates.empty()) continue;
      pair_votes.clear();
      // Sign variants of the scene directions: planes are signed, cylinder axes are not.
      const int sa_max = a.ref.type == FeatureType::kCylinder ? 2 : 1;
      const int sb_max = b.ref.type == FeatureType::kCylinder ? 2 : 1;
      // The scene angle of each sign variant, once per pair rather than once per model pair.
      double scene_angle[2][2] = {};
      for (int sa = 0; sa < sa_max; ++sa)
        for (int sb = 0; sb < sb_max; ++sb)
          scene_angle[sa][sb] = angle_between(sa ? Eigen::Vector3d(-a.dir) : a.dir, sb ? Eigen::Vector3d(-b.dir) : b.dir);
      for (const auto& mp : candidates) {
        if (mp.angle < kMinPairAngle || mp.angle > M_PI - kMinPairAngle) continue;
        if (!fit_table[i][fit_index(mp.first)] || !fit_table[j][fit_index(mp.second)]) continue;
        const Eigen::Vector3d a_O = model_dir(mp.first), b_O = model_dir(mp.second);
        for (int sa = 0; sa < sa_max; ++sa)
          for (int sb = 0; sb < sb_max; ++sb) {
            const Eigen::Vector3d a_C = sa ? Eigen::Vector3d(-a.dir) : a.dir;
            const Eigen::Vector3d b_C = sb ? Eigen::Vector3d(-b.dir) : b.dir;
            if (std::abs(scene_angle[sa][sb] - mp.angle) > tol) continue;
            Vote v;
            v.model = model_index;
            v.scene = {a.ref, b.ref};
            v.model_feature = {mp.first, mp.second};
            v.R_CO = rotation_from_directions(a_O, b_O, a_C, b_C);
            // A plane can only be seen if its rotated outward normal faces the camera.
            bool visible = true;
            for (int k = 0; k < 2; ++k) {
              if (v.scene[k].type != FeatureType::kPlane) continue;
              const ScenePlane& sp = scene.planes[v.scene[k].index];
              const Eigen::Vector3d n = v.R_CO * model.planes[v.model_feature[k].index].normal_O.normalized();
              if (n.dot(sp.centroid_C) >= 0.0 || angle_between(n, sp.normal_C.normalized()) > tol) visible = false;
            }
            if (!visible) continue;
            v.R_CO_folded = fold_symmetry(v.R_CO, model.symmetries, &v.symmetry);
            // Symmetric faces give the same orientation more than once: one scene pair, one vote.
            bool repeated = false;
            for (const auto& o : pair_votes)
              if (symmetric_rotation_angle(o.R_CO_folded, v.R_CO_folded, model.symmetries) < 0.5 * params.hough_bin &&
                  same_features_up_to_symmetry(model, o, v)) {
                repeated = true;
                break;
              }
            if (!repeated) pair_votes.push_back(v);
          }
      }
      votes.insert(votes.end(), pair_votes.begin(), pair_votes.end());
    }
  }
  counts.votes = static_cast<long long>(votes.size());
  return votes;
}

}  // namespace binpick::recognition
