// Poses from a single whole face: normal plus covering-rectangle axes give the rotation.
#include "face_poses.hpp"

#include <cmath>
#include <utility>

namespace binpick::recognition {

std::vector<Pose> face_poses(const ObjectModel& model, int face, const ScenePlane& plane, double min_fill, double slack) {
  std::vector<Pose> out;
  if (face < 0 || face >= static_cast<int>(model.planes.size())) return out;
  // An ignored face (the paper's base plane) casts no pair votes, but seen whole it still fixes
  // the pose: whether to pose from it is the caller's choice.
  const PlanarFeature& mp = model.planes[face];
  // Long and short sides of both rectangles, with the axis along each.
  auto sides = [](double hu, double hv, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    return hu >= hv ? std::make_pair(std::make_pair(hu, hv), std::make_pair(u, v))
                    : std::make_pair(std::make_pair(hv, hu), std::make_pair(v, u));
  };
  const auto [m_half, m_axes] = sides(mp.rect_half_u, mp.rect_half_v, mp.rect_axis_u_O, mp.rect_axis_v_O);
  const auto [s_half, s_axes] = sides(plane.rect_half_u, plane.rect_half_v, plane.rect_axis_u_C, plane.rect_axis_v_C);
  auto fits = [&](double s, double m) { return s >= min_fill * m && s <= m + slack; };
  if (!fits(s_half.first, m_half.first) || !fits(s_half.second, m_half.second)) return out;
  const Eigen::Vector3d n_O = mp.normal_O.normalized(), n_C = plane.normal_C.normalized();
  const bool square = m_half.second > min_fill * m_half.first;
  const int turns = square ? 4 : 2;
  for (int k = 0; k < turns; ++k) {
    // Scene in-plane axis the model's long axis goes to: ±long (k = 0, 1), ±short (square only).
    Eigen::Vector3d a_C = k < 2 ? s_axes.first : s_axes.second;
    if (k % 2 == 1) a_C = -a_C;
    a_C = (a_C - a_C.dot(n_C) * n_C).normalized();
    const Eigen::Vector3d a_O = (m_axes.first - m_axes.first.dot(n_O) * n_O).normalized();
    Eigen::Matrix3d B_O, B_C;
    B_O << n_O, a_O, n_O.cross(a_O);
    B_C << n_C, a_C, n_C.cross(a_C);
    Pose X = Pose::Identity();
    X.linear() = B_C * B_O.transpose();
    X.translation() = plane.rect_center_C - X.linear() * mp.rect_center_O;
    out.push_back(X);
  }
  return out;
}

}  // namespace binpick::recognition
