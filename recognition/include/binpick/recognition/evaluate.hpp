// Evaluation of recognition against ground truth (DESIGN.md §6, BOP metrics): per object the
// symmetry-aware rotation error, translation error and MSSD; recall, precision, a precision-recall
// curve over the peak threshold, and how many undetected objects the possible objects cover.
// Ground truth is used here only, never by recognition itself.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/object_model.hpp"
#include "binpick/recognition/recognize.hpp"

#include <vector>

namespace binpick::recognition {

struct GroundTruthObject {
  int id = 0;
  int model = 0;
  Pose X_WO = Pose::Identity();
  double visible_fraction = 1.0;
};

struct EvaluationParams {
  double mssd_fraction = 0.1;   ///< correct when MSSD <= mssd_fraction · diameter
  double min_visible = 0.5;     ///< recall_visible counts objects at least this visible
  double box_inflation = 0.01;  ///< m added to a possible object's boundary box for coverage
};

struct ObjectEvaluation {
  int gt_id = 0;
  int detection = -1;              ///< index into result.detected of the matched detection, -1 none
  double rotation_error = 0.0;     ///< rad, symmetry-aware, of the nearest detection of its model
  double translation_error = 0.0;  ///< m
  double mssd = 0.0;               ///< m
  double mssd_relative = 0.0;      ///< mssd / diameter
  bool correct = false;
  bool covered_by_possible = false;  ///< not detected but inside an (inflated) possible-object box
};

struct PrecisionRecallPoint {
  int peak_threshold = 0;
  int detections = 0;
  int correct = 0;
  double precision = 0.0;
  double recall = 0.0;  ///< over objects with visible_fraction >= min_visible
};

/// The counts of EvaluationResult restricted to one model: its detections and its ground truth.
struct ModelEvaluation {
  int detections = 0;
  int correct = 0;
  int false_detections = 0;
  int objects = 0;          ///< ground-truth objects of this model
  int visible_objects = 0;  ///< of them, visible_fraction >= min_visible
  int visible_correct = 0;
  double recall_visible = 0.0;  ///< 1 when no object of this model is visible
  double precision = 0.0;       ///< 1 when there is no detection of this model
};

struct EvaluationResult {
  std::vector<ObjectEvaluation> objects;   ///< one per ground-truth object, same order
  std::vector<ModelEvaluation> per_model;  ///< one per model, in the order of `models`
  int detections = 0;
  int correct = 0;
  int false_detections = 0;
  int visible_objects = 0;  ///< ground truth with visible_fraction >= min_visible
  int visible_correct = 0;
  double recall_visible = 0.0;
  double recall_all = 0.0;
  double precision = 0.0;  ///< 1 when there is no detection
  int undetected = 0;
  int undetected_covered = 0;
  double undetected_covered_fraction = 0.0;
  /// Over the detections' peak_votes (thresholds from the smallest to the largest seen): a
  /// detection at a peak below the recognition's high_threshold does not exist, so run recognition
  /// with a low high_threshold to get the whole curve.
  std::vector<PrecisionRecallPoint> pr_curve;
};

/// BOP MSSD: min over symmetries S of max over model vertices x of
/// ||X_est·x − X_gt·(S x)|| (boundary-box corners when the model has no mesh).
double mssd(const ObjectModel& model, const Pose& X_est, const Pose& X_gt);

/// min over symmetries S of the angle between R_est and R_gt·S.
double symmetric_rotation_error(const ObjectModel& model, const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt);

/// Detections are matched greedily, highest score (then peak) first, to the unmatched ground-truth
/// object of the same model with the smallest MSSD; correct when MSSD <= mssd_fraction·diameter.
/// Throws InputError when a ground-truth or detected model index is out of range.
EvaluationResult evaluate(const std::vector<ObjectModel>& models, const RecognitionResult& result,
                          const std::vector<GroundTruthObject>& ground_truth, const EvaluationParams& params = {});

}  // namespace binpick::recognition
