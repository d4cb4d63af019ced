// Recognition judged against ground truth, as JSON for logs and `binpick recognize --gt`.
#pragma once

#include "binpick/app/trial.hpp"
#include "binpick/recognition/evaluate.hpp"

#include <filesystem>

namespace binpick::app {

Json evaluation_to_json(const recognition::EvaluationResult& e);
/// The counts only (no per-object list, no curve), for per-frame logs.
Json evaluation_to_json_brief(const recognition::EvaluationResult& e);
/// Reads scene_gt.json ({"objects": [{"id", "model", pose, "visible_fraction"}]}) and evaluates.
Json evaluate_against_file(const std::vector<ObjectModel>& models, const recognition::RecognitionResult& result,
                           const std::filesystem::path& gt_file);

}  // namespace binpick::app
