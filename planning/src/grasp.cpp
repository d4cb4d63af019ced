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
// Rotations about a revolution axis at which a grasp's image is tried.
constexpr int kContinuousSymmetrySamples = 12;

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
  // Symmetric images of each grasp (rotations about symmetry_center_O); a revolution axis is
  // sampled every 30°, enough for the approach search below to find a jaw axis near horizontal.
  std::vector<std::pair<Eigen::Matrix3d, int>> images;
  const std::size_t n_sym = std::max<std::size_t>(1, model.symmetries.size());
  const bool continuous = model.continuous_symmetry_axis_O.squaredNorm() > 0;
  const int n_cont = continuous ? kContinuousSymmetrySamples : 1;
  for (int k = 0; k < n_cont; ++k) {
    const Eigen::Matrix3d R_cont =
        continuous ? Eigen::AngleAxisd(2.0 * M_PI * k / n_cont, model.continuous_symmetry_axis_O.normalized()).toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
    for (std::size_t s = 0; s < n_sym; ++s)
      images.emplace_back(R_cont * (model.symmetries.empty() ? Eigen::Matrix3d::Identity() : model.symmetries[s]),
                          model.symmetries.empty() ? -1 : static_cast<int>(s));
  }
  const Eigen::Vector3d& c_O = model.symmetry_center_O;
  for (std::size_t g = 0; g < model.grasps.size(); ++g) {
    const GraspPoint& grasp = model.grasps[g];
    if ((grasp.contact_b_O - grasp.contact_a_O).norm() < 1e-9) continue;
    // A model-given approach bounds the directions: approach_O turned about the jaw axis by at
    // most approach_range (0 = exactly approach_O); otherwise any direction normal to the jaw axis.
    const bool bounded = grasp.approach_O.norm() > 1e-9;
    const double range = bounded ? std::clamp(grasp.approach_range, 0.0, M_PI) : M_PI;
    for (const auto& [R_sym, s] : images) {
      const Eigen::Vector3d p_W = X_WO * (R_sym * (grasp.center_O() - c_O) + c_O);
      const Eigen::Vector3d jaw_W = (R_WO * R_sym * grasp.jaw_axis_O()).normalized();
      // Straight down projected onto the plane normal to the jaw axis: the closest to vertical.
      const Eigen::Vector3d down_W = -Eigen::Vector3d::UnitZ() + jaw_W.z() * jaw_W;
      Eigen::Vector3d z0_W;
      double offset = 0.0;  // angle of z0 from the middle of the allowed range
      if (bounded) {
        z0_W = R_WO * R_sym * grasp.approach_O;
        z0_W -= z0_W.dot(jaw_W) * jaw_W;
        if (z0_W.norm() < 1e-6) continue;
        z0_W.normalize();
        if (range > 0.0 && down_W.norm() > 1e-6) {
          // Turn towards straight down as far as the range allows.
          const Eigen::Vector3d d = down_W.normalized();
          offset = std::clamp(std::atan2(jaw_W.dot(z0_W.cross(d)), z0_W.dot(d)), -range, range);
          z0_W = Eigen::AngleAxisd(offset, jaw_W) * z0_W;
        }
      } else {
        if (down_W.norm() < 1e-6) continue;  // jaw axis vertical: no approach from above
        z0_W = down_W.normalized();
      }
      for (int k = 0; k <= 2 * std::max(0, rotations); ++k) {
        // 0, +1, -1, +2, -2, ... steps about the jaw axis.
        const int signed_k = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
        const double angle = signed_k * rotation_step;
        if (bounded && std::abs(offset + angle) > range + 1e-9) continue;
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
          c.symmetry = s;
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
  // The model lists its grasps best first: each grasp's approaches, most vertical first, before the next grasp.
  std::stable_sort(out.begin(), out.end(), [](const GraspCandidate& a, const GraspCandidate& b) {
    return a.grasp != b.grasp ? a.grasp < b.grasp : a.tilt < b.tilt;
  });
  return out;
}

}  // namespace binpick::planning
