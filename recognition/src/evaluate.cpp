// BOP-style evaluation of detected and possible objects.
#include "binpick/recognition/evaluate.hpp"

#include "binpick/core/error.hpp"
#include "pairs.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

namespace binpick::recognition {

namespace {

std::vector<Eigen::Vector3d> model_points(const ObjectModel& model) {
  if (!model.mesh.vertices.empty()) return model.mesh.vertices;
  std::vector<Eigen::Vector3d> pts;
  const auto& box = model.boundary_box;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    pts.push_back(box.X_AB * Eigen::Vector3d(s.cwiseProduct(box.half_extents)));
  }
  return pts;
}

double diameter_of(const ObjectModel& m) {
  if (m.diameter > 0.0) return m.diameter;
  const auto pts = model_points(m);
  double d = 0.0;
  for (const auto& a : pts)
    for (const auto& b : pts) d = std::max(d, (a - b).norm());
  return d;
}

struct Matching {
  std::vector<int> gt_of_detection;  // -1 = false detection
  std::vector<int> detection_of_gt;  // -1 = not detected
};

Matching match(const std::vector<ObjectModel>& models, const std::vector<DetectedObject>& det, const std::vector<int>& order,
               const std::vector<GroundTruthObject>& gt, const std::vector<std::vector<double>>& mssd_table, double fraction) {
  Matching m{std::vector<int>(det.size(), -1), std::vector<int>(gt.size(), -1)};
  for (int d : order) {
    int best = -1;
    double best_v = std::numeric_limits<double>::infinity();
    for (std::size_t g = 0; g < gt.size(); ++g) {
      if (m.detection_of_gt[g] >= 0 || gt[g].model != det[d].model) continue;
      const double v = mssd_table[d][g];
      if (v <= fraction * diameter_of(models[gt[g].model]) && v < best_v) {
        best_v = v;
        best = static_cast<int>(g);
      }
    }
    if (best >= 0) {
      m.gt_of_detection[d] = best;
      m.detection_of_gt[best] = d;
    }
  }
  return m;
}

bool in_box(const OrientedBox& box, const Eigen::Vector3d& p, double tol) {
  const Eigen::Vector3d q = box.X_AB.inverse() * p;
  return (q.cwiseAbs() - box.half_extents).maxCoeff() <= tol;
}

}  // namespace

double mssd(const ObjectModel& model, const Pose& X_est, const Pose& X_gt) {
  const auto pts = model_points(model);
  std::vector<Eigen::Matrix3d> syms = model.symmetries;
  if (syms.empty()) syms.push_back(Eigen::Matrix3d::Identity());
  // A continuous symmetry: the discrete ones composed with turns about the axis in 1-degree steps
  // (at most half a degree off the best turn: 0.4 % of the radius, far below the 10 % threshold).
  const Eigen::Vector3d& axis = model.continuous_symmetry_axis_O;
  if (axis.norm() > 1e-9) {
    const std::vector<Eigen::Matrix3d> discrete = syms;
    syms.clear();
    for (int k = 0; k < 360; ++k) {
      const Eigen::Matrix3d T = Eigen::AngleAxisd(k * M_PI / 180.0, axis.normalized()).toRotationMatrix();
      for (const auto& S : discrete) syms.push_back(T * S);
    }
  }
  // Symmetries turn the model about its symmetry centre.
  const Eigen::Vector3d& c = model.symmetry_center_O;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& S : syms) {
    double worst = 0.0;
    for (const auto& x : pts) {
      worst = std::max(worst, (X_est * x - X_gt * Eigen::Vector3d(S * (x - c) + c)).norm());
      if (worst >= best) break;
    }
    best = std::min(best, worst);
  }
  return best;
}

double symmetric_rotation_error(const ObjectModel& model, const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt) {
  return symmetric_rotation_angle(R_est, R_gt, model.symmetries);
}

EvaluationResult evaluate(const std::vector<ObjectModel>& models, const RecognitionResult& result,
                          const std::vector<GroundTruthObject>& gt, const EvaluationParams& params) {
  const int nm = static_cast<int>(models.size());
  for (const auto& g : gt)
    require_input(g.model >= 0 && g.model < nm, "ground truth object " + std::to_string(g.id) + ": model index " +
                                                    std::to_string(g.model) + " out of range 0.." + std::to_string(nm - 1));
  for (const auto& d : result.detected)
    require_input(d.model >= 0 && d.model < nm, "detection: model index " + std::to_string(d.model) + " out of range");
  for (const auto& p : result.possible)
    require_input(p.model >= 0 && p.model < nm, "possible object: model index " + std::to_string(p.model) + " out of range");

  const auto& det = result.detected;
  std::vector<std::vector<double>> table(det.size(), std::vector<double>(gt.size(), std::numeric_limits<double>::infinity()));
  for (std::size_t d = 0; d < det.size(); ++d)
    for (std::size_t g = 0; g < gt.size(); ++g)
      if (det[d].model == gt[g].model) table[d][g] = mssd(models[gt[g].model], det[d].X_WO, gt[g].X_WO);
  std::vector<int> order(det.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (det[a].score != det[b].score) return det[a].score > det[b].score;
    return det[a].peak_votes > det[b].peak_votes;
  });
  const Matching m = match(models, det, order, gt, table, params.mssd_fraction);

  EvaluationResult r;
  r.detections = static_cast<int>(det.size());
  for (std::size_t g = 0; g < gt.size(); ++g) {
    ObjectEvaluation e;
    e.gt_id = gt[g].id;
    const ObjectModel& model = models[gt[g].model];
    int nearest = m.detection_of_gt[g];
    if (nearest < 0) {  // report errors of the nearest same-model detection even when wrong
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t d = 0; d < det.size(); ++d)
        if (table[d][g] < best) {
          best = table[d][g];
          nearest = static_cast<int>(d);
        }
    }
    if (nearest >= 0) {
      e.rotation_error = symmetric_rotation_error(model, det[nearest].X_WO.linear(), gt[g].X_WO.linear());
      e.translation_error = (det[nearest].X_WO.translation() - gt[g].X_WO.translation()).norm();
      e.mssd = table[nearest][g];
      e.mssd_relative = e.mssd / diameter_of(model);
    } else {
      e.rotation_error = e.translation_error = e.mssd = e.mssd_relative = std::numeric_limits<double>::infinity();
    }
    e.detection = m.detection_of_gt[g];
    e.correct = e.detection >= 0;
    const bool visible = gt[g].visible_fraction >= params.min_visible;
    if (visible) ++r.visible_objects;
    if (e.correct) {
      ++r.correct;
      if (visible) ++r.visible_correct;
    } else {
      ++r.undetected;
      const Eigen::Vector3d centre = gt[g].X_WO * model.boundary_box.X_AB.translation();
      for (const auto& p : result.possible) {
        if (p.model != gt[g].model) continue;
        for (const auto& X : p.X_WO_representatives)
          if (in_box(model.boundary_box.transformed(X), centre, params.box_inflation)) e.covered_by_possible = true;
      }
      if (e.covered_by_possible) ++r.undetected_covered;
    }
    r.objects.push_back(e);
  }
  r.per_model.assign(models.size(), ModelEvaluation{});
  for (const auto& d : det) ++r.per_model[d.model].detections;
  for (std::size_t g = 0; g < gt.size(); ++g) {
    ModelEvaluation& pm = r.per_model[gt[g].model];
    const bool visible = gt[g].visible_fraction >= params.min_visible;
    ++pm.objects;
    pm.visible_objects += visible ? 1 : 0;
    if (r.objects[g].correct) {
      ++pm.correct;
      pm.visible_correct += visible ? 1 : 0;
    }
  }
  for (auto& pm : r.per_model) {
    pm.false_detections = pm.detections - pm.correct;
    pm.precision = pm.detections > 0 ? static_cast<double>(pm.correct) / pm.detections : 1.0;
    pm.recall_visible = pm.visible_objects > 0 ? static_cast<double>(pm.visible_correct) / pm.visible_objects : 1.0;
  }
  r.false_detections = r.detections - r.correct;
  r.precision = r.detections > 0 ? static_cast<double>(r.correct) / r.detections : 1.0;
  r.recall_all = gt.empty() ? 1.0 : static_cast<double>(r.correct) / gt.size();
  r.recall_visible = r.visible_objects > 0 ? static_cast<double>(r.visible_correct) / r.visible_objects : 1.0;
  r.undetected_covered_fraction = r.undetected > 0 ? static_cast<double>(r.undetected_covered) / r.undetected : 1.0;

  // Precision-recall over the peak threshold: keep detections with peak_votes >= tau and rematch.
  int lo = std::numeric_limits<int>::max(), hi = 0;
  for (const auto& d : det) {
    lo = std::min(lo, d.peak_votes);
    hi = std::max(hi, d.peak_votes);
  }
  for (int tau = lo; tau <= hi && !det.empty(); ++tau) {
    std::vector<int> sub;
    for (int d : order)
      if (det[d].peak_votes >= tau) sub.push_back(d);
    const Matching mt = match(models, det, sub, gt, table, params.mssd_fraction);
    PrecisionRecallPoint p;
    p.peak_threshold = tau;
    p.detections = static_cast<int>(sub.size());
    int vis_ok = 0;
    for (std::size_t g = 0; g < gt.size(); ++g)
      if (mt.detection_of_gt[g] >= 0) {
        ++p.correct;
        if (gt[g].visible_fraction >= params.min_visible) ++vis_ok;
      }
    p.precision = p.detections > 0 ? static_cast<double>(p.correct) / p.detections : 1.0;
    p.recall = r.visible_objects > 0 ? static_cast<double>(vis_ok) / r.visible_objects : 1.0;
    r.pr_curve.push_back(p);
  }
  return r;
}

}  // namespace binpick::recognition
