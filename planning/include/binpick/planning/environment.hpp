// Environment information (paper §5): the boxes planning checks against — reliable boxes of
// detected objects, uncertain boxes of possible objects, ground-truth boxes, and the bin.
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"
#include "binpick/core/pick_plan.hpp"
#include "binpick/core/scene.hpp"

#include <utility>
#include <vector>

namespace binpick::planning {

/// World box of a model's boundary box at X_WO.
OrientedBox object_box_W(const ObjectModel& model, const Pose& X_WO);

/// The bin as boxes (source 0 = floor, 1 = wall -x, 2 = wall +x, 3 = wall -y, 4 = wall +y).
std::vector<EnvironmentBox> bin_boxes(const BinParams& bin);

/// Boxes for one condition: kDetected = reliable + bin; kDetectedPossible = reliable + one
/// uncertain box per representative pose of every possible object + bin, leaving out the
/// representatives no object could take (centred outside the walls, under the floor, or inside a
/// detected object's box); kKnown = one known box per
/// `known_objects` entry (model index, X_WO; source = its index) + bin. Detected objects are the
/// candidates in every condition; in kKnown their own boxes are the known ones.
/// Throws InputError when a model index is out of range or a pose is not a valid rigid transform.
Environment build_environment(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& detected,
                              const std::vector<PossibleObject>& possible, Condition condition, const BinParams& bin,
                              const std::vector<std::pair<int, Pose>>& known_objects = {});

}  // namespace binpick::planning
