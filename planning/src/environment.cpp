// Environment information from recognition's output (or ground truth in the `known` condition).
#include "binpick/planning/environment.hpp"

#include <algorithm>
#include <cmath>

#include "binpick/core/error.hpp"

namespace binpick::planning {
namespace {

const ObjectModel& model_at(const std::vector<ObjectModel>& models, int index, const std::string& what) {
  require_input(
      index >= 0 && index < static_cast<int>(models.size()),
      what + ": model index " + std::to_string(index) + " is out of range (" + std::to_string(models.size()) + " models)");
  return models[index];
}

void require_pose(const Pose& X, const std::string& what) {
  require_input(is_valid_pose(X, 1e-6), what + ": pose " + to_string(X) + " is not a rigid transform");
}

}  // namespace

OrientedBox object_box_W(const ObjectModel& model, const Pose& X_WO) { return model.boundary_box.transformed(X_WO); }

std::vector<EnvironmentBox> bin_boxes(const BinParams& bin) {
  const Eigen::Vector3d s = bin.inner_size;
  const double t = bin.wall_thickness;
  auto make = [&](const Eigen::Vector3d& center, const Eigen::Vector3d& half, int source) {
    EnvironmentBox b;
    b.box_W.X_AB = Pose::Identity();
    b.box_W.X_AB.translation() = center;
    b.box_W.half_extents = half;
    b.kind = BoxKind::kBin;
    b.source = source;
    return b;
  };
  // Walls run from the floor's underside to the rim and cover the corners.
  const double wall_half_z = 0.5 * (s.z() + t);
  const double wall_cz = 0.5 * (s.z() - t);
  return {
      make({0, 0, -0.5 * t}, {0.5 * s.x() + t, 0.5 * s.y() + t, 0.5 * t}, 0),
      make({-0.5 * (s.x() + t), 0, wall_cz}, {0.5 * t, 0.5 * s.y() + t, wall_half_z}, 1),
      make({0.5 * (s.x() + t), 0, wall_cz}, {0.5 * t, 0.5 * s.y() + t, wall_half_z}, 2),
      make({0, -0.5 * (s.y() + t), wall_cz}, {0.5 * s.x(), 0.5 * t, wall_half_z}, 3),
      make({0, 0.5 * (s.y() + t), wall_cz}, {0.5 * s.x(), 0.5 * t, wall_half_z}, 4),
  };
}

Environment build_environment(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected,
                              const std::vector<PossibleObject>& possible, Condition condition, const BinParams& bin,
                              const std::vector<std::pair<int, Pose>>& known_objects) {
  require_input((bin.inner_size.array() > 0).all() && bin.wall_thickness > 0,
                "planning: bin inner_size and wall_thickness must be positive");
  Environment env;
  if (condition == Condition::kKnown) {
    for (std::size_t i = 0; i < known_objects.size(); ++i) {
      const std::string what = "known object " + std::to_string(i);
      const ObjectModel& m = model_at(models, known_objects[i].first, what);
      require_pose(known_objects[i].second, what);
      env.boxes.push_back({object_box_W(m, known_objects[i].second), BoxKind::kKnown, static_cast<int>(i)});
    }
  } else {
    for (std::size_t i = 0; i < detected.size(); ++i) {
      const std::string what = "detected object " + std::to_string(i);
      const ObjectModel& m = model_at(models, detected[i].model, what);
      require_pose(detected[i].X_WO, what);
      env.boxes.push_back({object_box_W(m, detected[i].X_WO), BoxKind::kReliable, static_cast<int>(i)});
    }
    if (condition == Condition::kDetectedPossible) {
      for (std::size_t i = 0; i < possible.size(); ++i) {
        const std::string what = "possible object " + std::to_string(i);
        const ObjectModel& m = model_at(models, possible[i].model, what);
        for (const Pose& X_WO : possible[i].X_WO_representatives) {
          require_pose(X_WO, what);
          const OrientedBox box = object_box_W(m, X_WO);
          // An object cannot be outside the bin's walls or below its floor: such a representative
          // is a voting artefact, and keeping it would only block picks next to the walls.
          const Eigen::Vector3d c = box.X_AB.translation();
          if (std::abs(c.x()) > 0.5 * bin.inner_size.x() || std::abs(c.y()) > 0.5 * bin.inner_size.y() || c.z() < 0.0) continue;
          // Nor can it be centred inside a detected object's box: two solids cannot share that
          // space, so it is a detected object seen again at a low peak (the reliable box stays).
          if (std::any_of(env.boxes.begin(), env.boxes.begin() + static_cast<long>(detected.size()),
                          [&](const EnvironmentBox& r) { return r.box_W.contains(c); }))
            continue;
          env.boxes.push_back({box, BoxKind::kUncertain, static_cast<int>(i)});
        }
      }
    }
  }
  for (EnvironmentBox& b : bin_boxes(bin)) env.boxes.push_back(b);
  return env;
}

}  // namespace binpick::planning
