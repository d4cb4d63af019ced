#include "json_util.hpp"

#include "binpick/core/error.hpp"

#include <cmath>

namespace binpick::app {

Json pose_to_json(const Pose& X) {
  const Eigen::AngleAxisd aa(X.linear());
  const Eigen::Vector3d rv = aa.angle() * aa.axis();
  Json m = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(X.matrix()(r, c));
  return Json{{"position", {X.translation().x(), X.translation().y(), X.translation().z()}},
              {"rotation_vector", {rv.x(), rv.y(), rv.z()}},
              {"X", m}};
}

Pose pose_from_json(const Json& j, const std::string& where) {
  Pose X = Pose::Identity();
  if (j.contains("X")) {
    const Json& m = j["X"];
    require_input(m.is_array() && m.size() == 16, where + ": key 'X' must be 16 numbers (4x4 row-major)");
    for (int i = 0; i < 16; ++i) {
      require_input(m[i].is_number(), where + ": key 'X' must be 16 numbers (4x4 row-major)");
      X.matrix()(i / 4, i % 4) = m[i].get<double>();
    }
  } else {
    require_input(j.contains("position") && j["position"].is_array() && j["position"].size() == 3,
                  where + ": a pose needs 'X' (16 numbers) or 'position' [x, y, z] and 'rotation_vector'");
    Eigen::Vector3d p, rv = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      require_input(j["position"][i].is_number(), where + ": key 'position' must be 3 numbers");
      p[i] = j["position"][i].get<double>();
    }
    if (j.contains("rotation_vector")) {
      require_input(j["rotation_vector"].is_array() && j["rotation_vector"].size() == 3,
                    where + ": key 'rotation_vector' must be 3 numbers");
      for (int i = 0; i < 3; ++i) rv[i] = j["rotation_vector"][i].get<double>();
    }
    X.translation() = p;
    if (rv.norm() > 0) X.linear() = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
  }
  require_input(is_valid_pose(X, 1e-4), where + ": a pose is not a finite rigid transform");
  return X;
}

Json recognition_stats_to_json(const recognition::RecognitionStats& s) {
  return Json{{"planes", s.planes},
              {"cylinders", s.cylinders},
              {"scene_pairs", s.scene_pairs},
              {"comparisons", s.comparisons},
              {"votes", s.votes},
              {"votes_pct_of_pairs", s.votes_pct_of_pairs},
              {"votes_pct_of_comparisons", s.votes_pct_of_comparisons},
              {"peaks", s.peaks},
              {"high_peaks", s.high_peaks},
              {"low_peaks", s.low_peaks},
              {"detected", s.detected},
              {"possible", s.possible},
              {"rejected_by_verify", s.rejected_by_verify},
              {"suppressed", s.suppressed},
              {"face_poses", s.face_poses},
              {"faces_held", s.faces_held},
              {"hough_bytes", s.hough_bytes},
              {"ms",
               {{"features", s.features_ms},
                {"voting", s.voting_ms},
                {"peaks", s.peaks_ms},
                {"positions", s.positions_ms},
                {"possible", s.possible_ms},
                {"refine", s.refine_ms},
                {"total", s.total_ms}}}};
}

Json detections_to_json(const recognition::RecognitionResult& result) {
  Json detected = Json::array(), possible = Json::array();
  for (const auto& d : result.detected) {
    Json j = pose_to_json(d.X_WO);
    j["model"] = d.model;
    j["peak_votes"] = d.peak_votes;
    j["support"] = d.support;
    j["score"] = d.score;
    detected.push_back(j);
  }
  for (const auto& p : result.possible) {
    Json reps = Json::array();
    for (const auto& X : p.X_WO_representatives) reps.push_back(pose_to_json(X));
    possible.push_back(Json{{"model", p.model}, {"peak_votes", p.peak_votes}, {"representatives", reps}});
  }
  return Json{{"detected", detected}, {"possible", possible}, {"stats", recognition_stats_to_json(result.stats)}};
}

}  // namespace binpick::app
