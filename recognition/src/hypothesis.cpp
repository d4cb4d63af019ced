// What a pose hypothesis explains of the scene's patches, and the feature bookkeeping of votes.
#include "stages.hpp"

#include <algorithm>
#include <cmath>

namespace binpick::recognition::detail {

std::vector<SceneRef> features_of(const std::vector<int>& vote_ids, const std::vector<Vote>& votes) {
  std::vector<SceneRef> out;
  for (int v : vote_ids)
    for (const auto& s : votes[v].scene)
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  return out;
}

double overlap_fraction(const std::vector<SceneRef>& a, const std::vector<SceneRef>& b) {
  if (a.empty()) return 1.0;
  int n = 0;
  for (const auto& x : a)
    if (std::find(b.begin(), b.end(), x) != b.end()) ++n;
  return static_cast<double>(n) / a.size();
}

// Orders competing hypotheses made of the same patches (e.g. a half-turn that maps the seen faces
// onto faces of equal offsets).
Explanation explain(const ObjectModel& model, const SceneFeatures& scene, const Pose& X_CO, const RecognitionParams& p,
                    double slack, std::vector<char>* held) {
  Explanation e;
  if (held) held->assign(scene.planes.size(), 0);
  const Eigen::Matrix3d R = X_CO.linear();
  double predicted = 0.0, seen = 0.0;
  std::vector<double> seen_per_face(model.planes.size(), 0.0);
  // Per face and per call, not per scene plane (the same values: explain() runs for every
  // hypothesis against every patch of the frame).
  std::vector<Eigen::Vector3d> n_C(model.planes.size());
  for (std::size_t f = 0; f < model.planes.size(); ++f) {
    const auto& mp = model.planes[f];
    n_C[f] = R * mp.normal_O;
    if (mp.ignore) continue;
    if (n_C[f].dot(X_CO * mp.centroid_O) < 0.0) predicted += mp.area;
  }
  const double cos_tol = std::cos(p.pair_angle_tol);
  const Pose X_OC = X_CO.inverse();
  for (std::size_t k = 0; k < scene.planes.size(); ++k) {
    const ScenePlane& sp = scene.planes[k];
    const Eigen::Vector3d c_O = X_OC * sp.rect_center_C;
    const Eigen::Vector3d n_s = sp.normal_C.normalized();
    for (std::size_t f = 0; f < model.planes.size(); ++f) {
      const auto& mp = model.planes[f];
      if (mp.ignore || n_C[f].dot(n_s) < cos_tol) continue;
      if (std::abs(mp.normal_O.dot(c_O) - mp.offset) > p.conflict_tolerance) continue;
      const Eigen::Vector3d q = c_O - mp.rect_center_O;
      if (std::abs(q.dot(mp.rect_axis_u_O)) > mp.rect_half_u + slack ||
          std::abs(q.dot(mp.rect_axis_v_O)) > mp.rect_half_v + slack)
        continue;
      ++e.planes;
      seen_per_face[f] = std::min(mp.area, seen_per_face[f] + sp.area);
      if (held) (*held)[k] = 1;
      break;
    }
  }
  for (double a : seen_per_face) seen += a;
  e.fit = predicted > 0.0 ? std::min(1.0, seen / predicted) : 0.0;
  return e;
}

}  // namespace binpick::recognition::detail
