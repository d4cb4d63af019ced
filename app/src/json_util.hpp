// JSON forms of poses and recognition output shared by the subcommands.
#pragma once

#include "binpick/app/trial.hpp"
#include "binpick/core/perception.hpp"
#include "binpick/recognition/recognize.hpp"

namespace binpick::app {

/// {"position": [x,y,z], "rotation_vector": [rx,ry,rz], "X": 16 numbers row-major}.
Json pose_to_json(const Pose& X);
/// Reads {"X": 16 numbers} or {"position", "rotation_vector"}; `where` names the file for errors.
Pose pose_from_json(const Json& j, const std::string& where);
Json recognition_stats_to_json(const recognition::RecognitionStats& s);
Json detections_to_json(const recognition::RecognitionResult& result);

}  // namespace binpick::app
