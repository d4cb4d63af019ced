// Ranking and grasp poses: which object first, and how the gripper meets it (paper §6: "the
// manipulator approaches the objects from above" and "grasps the top object").
#include "binpick/planning/planner.hpp"

#include "binpick/planning/environment.hpp"
#include "box_extent.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace binpick::planning {
namespace {

// Beyond this the "from above" straight line turns into a side approach the bin walls forbid.
constexpr double kMaxTilt = 60.0 * M_PI / 180.0;

}  // namespace

std::vector<int> rank_highest_first(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected) {
  std::vector<double> top(detected.size(), -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < detected.size(); ++i) {
    const int m = detected[i].model;
    if (m < 0 || m >= static_cast<int>(models.size())) continue;  // plan_pick reports it
    top[i] = highest_z(object_box_W(models[m], detected[i].X_WO));
  }
  std::vector<int> order(detected.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return top[a] > top[b]; });
  return order;
}

std::vector<GraspCandidate> grasp_candidates(const ObjectModel& model, const Pose& X_WO, bool flips, int rotations,
                                             double rotation_step) {
  std::vector<GraspCandidate> out;
  const Eigen::Matrix3d R_WO = X_WO.linear();
  const std::size_t n_sym = std::max<std::size_t>(1, model.symmetries.size());
  for (std::size_t g = 0; g < model.grasps.size(); ++g) {
    const GraspPoint& grasp = model.grasps[g];
    if ((grasp.contact_b_O - grasp.contact_a_O).norm() < 1e-9) continue;
    // A model-given approach is exact; otherwise any direction normal to the jaw axis works.
    const bool fixed_approach = grasp.approach_O.norm() > 1e-9;
    const int n_rot = fixed_approach ? 0 : std::max(0, rotations);
    for (std::size_t s = 0; s < n_sym; ++s) {
      const Eigen::Matrix3d R_sym = model.symmetries.empty() ? Eigen::Matrix3d::Identity() : model.symmetries[s];
      const Eigen::Vector3d p_W = X_WO * (R_sym * grasp.center_O());
      const Eigen::Vector3d jaw_W = (R_WO * R_sym * grasp.jaw_axis_O()).normalized();
      Eigen::Vector3d z0_W;
      if (fixed_approach) {
        z0_W = R_WO * R_sym * grasp.approach_O;
        z0_W -= z0_W.dot(jaw_W) * jaw_W;
      } else {
        // Straight down projected onto the plane normal to the jaw axis: the closest allowed.
        z0_W = -Eigen::Vector3d::UnitZ() + jaw_W.z() * jaw_W;
      }
      if (z0_W.norm() < 1e-6) continue;  // jaw axis vertical: no approach from above
      z0_W.normalize();
      for (int k = 0; k <= 2 * n_rot; ++k) {
        // 0, +1, -1, +2, -2, ... steps about the jaw axis.
        const int signed_k = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
        const double angle = signed_k * rotation_step;
        const Eigen::Vector3d z_W = (Eigen::AngleAxisd(angle, jaw_W) * z0_W).normalized();
        const double tilt = std::acos(std::clamp(-z_W.z(), -1.0, 1.0));
        if (tilt > kMaxTilt) continue;
        for (int f = 0; f < (flips ? 2 : 1); ++f) {
          const Eigen::Vector3d y_W = f == 0 ? jaw_W : Eigen::Vector3d(-jaw_W);
          GraspCandidate c;
          c.X_WG.linear().col(0) = y_W.cross(z_W);
          c.X_WG.linear().col(1) = y_W;
          c.X_WG.linear().col(2) = z_W;
          c.X_WG.translation() = p_W;
          c.jaw_opening = grasp.jaw_opening;
          c.grasp = static_cast<int>(g);
          c.symmetry = model.symmetries.empty() ? -1 : static_cast<int>(s);
          c.flipped = f == 1;
          c.tilt = tilt;
          c.approach_rotation = angle;
          // Symmetric images often coincide with another grasp: keep one of each.
          const bool duplicate = std::any_of(out.begin(), out.end(), [&](const GraspCandidate& o) {
            return (o.X_WG.translation() - c.X_WG.translation()).norm() < 1e-4 &&
                   (o.X_WG.linear() - c.X_WG.linear()).cwiseAbs().maxCoeff() < 1e-4;
          });
          if (!duplicate) out.push_back(c);
        }
      }
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const GraspCandidate& a, const GraspCandidate& b) { return a.tilt < b.tilt; });
  return out;
}

}  // namespace binpick::planning
