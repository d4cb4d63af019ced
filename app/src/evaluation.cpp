#include "evaluation.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "json_util.hpp"

namespace binpick::app {

Json evaluation_to_json(const recognition::EvaluationResult& e) {
  Json pr = Json::array();
  for (const auto& p : e.pr_curve)
    pr.push_back(Json{{"threshold", p.peak_threshold}, {"precision", p.precision}, {"recall", p.recall}});
  Json objects = Json::array();
  for (const auto& o : e.objects)
    objects.push_back(Json{{"id", o.gt_id},
                           {"correct", o.correct},
                           {"mssd_relative", o.mssd_relative},
                           {"rotation_error", o.rotation_error},
                           {"translation_error", o.translation_error},
                           {"covered_by_possible", o.covered_by_possible}});
  Json per_model = Json::array();
  for (std::size_t m = 0; m < e.per_model.size(); ++m) {
    const auto& pm = e.per_model[m];
    per_model.push_back(Json{{"model", m},
                             {"detections", pm.detections},
                             {"correct", pm.correct},
                             {"false_detections", pm.false_detections},
                             {"objects", pm.objects},
                             {"visible_objects", pm.visible_objects},
                             {"visible_correct", pm.visible_correct},
                             {"recall_visible", pm.recall_visible},
                             {"precision", pm.precision}});
  }
  return Json{{"detections", e.detections},
              {"correct", e.correct},
              {"false_detections", e.false_detections},
              {"visible_objects", e.visible_objects},
              {"visible_correct", e.visible_correct},
              {"recall_visible", e.recall_visible},
              {"recall_all", e.recall_all},
              {"precision", e.precision},
              {"undetected", e.undetected},
              {"undetected_covered", e.undetected_covered},
              {"per_model", per_model},
              {"objects", objects},
              {"pr_curve", pr}};
}

Json evaluation_to_json_brief(const recognition::EvaluationResult& e) {
  Json j = evaluation_to_json(e);
  j.erase("objects");
  j.erase("pr_curve");
  return j;
}

Json evaluate_against_file(const std::vector<ObjectModel>& models, const recognition::RecognitionResult& result,
                           const std::filesystem::path& gt_file) {
  const std::string name = gt_file.string();
  Json j;
  try {
    j = Json::parse(read_text_file(gt_file));
  } catch (const Json::parse_error& e) {
    throw InputError(name + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
  }
  require_input(
      j.is_object() && j.contains("objects") && j["objects"].is_array(),
      name + ": expected {\"objects\": [{\"id\", \"model\", \"X\" or \"position\"/\"rotation_vector\", \"visible_fraction\"}]}");
  std::vector<recognition::GroundTruthObject> truth;
  for (const auto& o : j["objects"]) {
    recognition::GroundTruthObject g;
    g.id = o.value("id", static_cast<int>(truth.size()));
    g.model = o.value("model", 0);
    require_input(g.model >= 0 && g.model < static_cast<int>(models.size()),
                  name + ": object " + std::to_string(g.id) + " has model " + std::to_string(g.model) + " but only " +
                      std::to_string(models.size()) + " model(s) were given");
    g.X_WO = pose_from_json(o, name);
    g.visible_fraction = o.value("visible_fraction", 1.0);
    truth.push_back(g);
  }
  return evaluation_to_json(recognition::evaluate(models, result, truth));
}

}  // namespace binpick::app
