// Poses from one large visible face (beyond the paper): a scene plane whose covering rectangle has
// the size of a model face fixes the rotation up to the rectangle's half turn, and the position.
#pragma once
#include "binpick/core/object_model.hpp"
#include "binpick/recognition/features.hpp"

#include <vector>

namespace binpick::recognition {

/// Poses X_CO that put model face `face` onto `plane`: normals aligned (n_C = R·n_O), the
/// rectangles' long axes aligned (both signs; all four in-plane quarter turns when the face is
/// nearly square) and the rectangle centres coincident. Empty unless each side of the scene
/// rectangle is at least `min_fill` of the model side and at most the model side plus `slack` m
/// (a face seen whole, so its rectangle edges are the face's edges). Throws nothing.
std::vector<Pose> face_poses(const ObjectModel& model, int face, const ScenePlane& plane, double min_fill, double slack);

}  // namespace binpick::recognition
