// Target selection and the straight-line pick (paper §6): rank the detected objects, and take the
// first whose grasp approach and lift are free of collisions for the gripper (and the arm).
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"
#include "binpick/core/pick_plan.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/planning/robot_model.hpp"

#include <functional>
#include <vector>

namespace binpick::planning {

/// Order in which detected objects are tried (indices into `detected`, each at most once).
using Ranker =
    std::function<std::vector<int>(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected)>;

/// The paper's heuristic: highest top first (z of the highest corner of the world boundary box);
/// ties by index.
std::vector<int> rank_highest_first(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected);

/// One way to grasp an object: the gripper pose at the grasp and the jaw opening.
struct GraspCandidate {
  Pose X_WG = Pose::Identity();
  double jaw_opening = 0.0;
  int grasp = -1;                  ///< index into ObjectModel::grasps
  int symmetry = -1;               ///< index into ObjectModel::symmetries (-1 = none)
  bool flipped = false;            ///< y_G along -jaw axis (x_G flipped too): the same gripper, wrist turned by pi
  double tilt = 0.0;               ///< rad between z_G and straight down
  double approach_rotation = 0.0;  ///< rad about the jaw axis away from the most vertical approach
};

/// Gripper poses for every grasp point of the model and its symmetric images (the discrete
/// symmetries about symmetry_center_O; a revolution axis sampled every 30°): the approach
/// direction about the jaw axis closest to straight down, and that direction turned about the jaw
/// axis by ±k·rotation_step for k = 1..rotations. A grasp with an approach_O allows only
/// directions within approach_range of it (0 = exactly approach_O). Ordered by the model's grasp
/// order (model files list grasps best first), then by tilt (stable, so the most vertical comes
/// first). Approaches tilted more than 60° from vertical are left out. With `flips` each grasp
/// also appears with the jaw axis reversed (matters for the arm's wrist, not for the gripper's shape).
std::vector<GraspCandidate> grasp_candidates(const ObjectModel& model, const Pose& X_WO, bool flips, int rotations = 0,
                                             double rotation_step = 0.0);

/// Plans a pick: for each candidate in ranked order and each grasp candidate, checks the gripper
/// (palm + fingers at the grasp's jaw opening) swept from the approach start down to the grasp and
/// back up to the lift end, then (robot non-null and params.arm) IK at every sample_step along the
/// line seeded from the previous sample and the link shapes there, against every environment box
/// except the target's own (reliable box, and in kKnown the known box containing its centre).
/// The approach starts approach_height above the grasp, or further up the line if the gripper would
/// not yet be 1 cm above the bin rim (the highest kBin box) there; the lift ends lift_height up, or
/// later if the target would not yet be 1 cm above the rim, and never below the approach start.
/// Boxes are inflated by params.box_inflation, uncertain boxes by params.possible_inflation more. The robot base is at
/// params.X_WRobotBase.
/// found=false (with every rejection) when no candidate passes, also for zero candidates.
/// Throws InputError on a detected model index out of range or params out of range.
PickPlan plan_pick(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected, const Environment& env,
                   const PlanningParams& params, const RobotModel* robot, const Ranker& ranker = rank_highest_first);

}  // namespace binpick::planning
