// Scene YAML loading with validation: unknown keys, wrong types, out-of-range values and missing
// files are errors naming "<file>:<line>: key '<path>'" and what is expected.
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <sstream>
#include <vector>

namespace binpick {
namespace {

class Parser {
 public:
  explicit Parser(std::filesystem::path source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
    std::ostringstream os;
    os << source_.string();
    if (node.IsDefined() && node.Mark().line >= 0) os << ':' << node.Mark().line + 1;
    os << ": key '" << key << "': " << what;
    throw InputError(os.str());
  }

  /// Every key of `map` must be one of `allowed`.
  void check_keys(const YAML::Node& map, const std::string& path, std::initializer_list<const char*> allowed) const {
    check_keys(map, path, std::vector<const char*>(allowed));
  }
  void check_keys(const YAML::Node& map, const std::string& path, const std::vector<const char*>& allowed) const {
    if (!map.IsMap()) fail(map, path, "expected a mapping");
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(kv.first, join(path, key), "unknown key (expected one of: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

  double number(const YAML::Node& map, const std::string& path, const char* key, double value, double lo, double hi) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    const std::string k = join(path, key);
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
      fail(n, k, "expected a finite number, got '" + scalar_text(n) + "'");
    if (v < lo || v > hi) fail(n, k, "value " + scalar_text(n) + " out of range [" + fmt(lo) + ", " + fmt(hi) + "]");
    return v;
  }

  int integer(const YAML::Node& map, const std::string& path, const char* key, int value, int lo, int hi) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    const std::string k = join(path, key);
    long long v = 0;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) fail(n, k, "expected an integer, got '" + scalar_text(n) + "'");
    if (v < lo || v > hi)
      fail(n, k, "value " + scalar_text(n) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& map, const std::string& path, const char* key, bool value) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail(n, join(path, key), "expected true or false, got '" + scalar_text(n) + "'");
    return v;
  }

  std::string text(const YAML::Node& map, const std::string& path, const char* key, std::string value) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    if (!n.IsScalar()) fail(n, join(path, key), "expected a string");
    return n.as<std::string>();
  }

  Eigen::Vector3d vec3(const YAML::Node& map, const std::string& path, const char* key, Eigen::Vector3d value, double lo = -1e9,
                       double hi = 1e9) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    const std::string k = join(path, key);
    if (!n.IsSequence() || n.size() != 3) fail(n, k, "expected a list of 3 numbers [x, y, z]");
    for (int i = 0; i < 3; ++i) {
      double v = 0;
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v))
        fail(n[i], k, "expected a list of 3 finite numbers, got '" + scalar_text(n[i]) + "'");
      if (v < lo || v > hi) fail(n[i], k, "value " + scalar_text(n[i]) + " out of range [" + fmt(lo) + ", " + fmt(hi) + "]");
      value[i] = v;
    }
    return value;
  }

  template <typename Enum>
  Enum choice(const YAML::Node& map, const std::string& path, const char* key, Enum value,
              std::initializer_list<std::pair<const char*, Enum>> options) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return value;
    std::string list;
    for (const auto& [name, e] : options) {
      if (n.IsScalar() && n.as<std::string>() == name) return e;
      list += (list.empty() ? "" : ", ") + std::string(name);
    }
    fail(n, join(path, key), "expected one of: " + list + ", got '" + scalar_text(n) + "'");
  }

  std::filesystem::path file(const YAML::Node& map, const std::string& path, const char* key) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) fail(map, join(path, key), "missing (expected a file path)");
    if (!n.IsScalar()) fail(n, join(path, key), "expected a file path");
    std::filesystem::path p = n.as<std::string>();
    if (p.is_relative()) p = source_.parent_path() / p;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec)) fail(n, join(path, key), "file not found: " + p.lexically_normal().string());
    return p.lexically_normal();
  }

  static std::string scalar_text(const YAML::Node& n) {
    if (n.IsScalar()) return n.Scalar();
    if (n.IsSequence()) return "a list";
    if (n.IsMap()) return "a mapping";
    return "nothing";
  }
  static std::string fmt(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

 private:
  std::filesystem::path source_;
};

Pose parse_pose(const Parser& p, const YAML::Node& n, const std::string& path) {
  p.check_keys(n, path, {"position", "rpy"});
  if (!n["position"].IsDefined()) p.fail(n, path + ".position", "missing (expected [x, y, z] in metres)");
  const Eigen::Vector3d xyz = p.vec3(n, path, "position", Eigen::Vector3d::Zero());
  const Eigen::Vector3d rpy = p.vec3(n, path, "rpy", Eigen::Vector3d::Zero(), -10.0, 10.0);
  return pose_from_xyz_rpy(xyz, rpy);
}

// A gripper's keys: under planning.gripper in a scene, at the top level of a gripper file.
const std::vector<const char*> kGripperKeys = {"palm_half_extents", "finger_half_extents", "max_opening",   "finger_reach",
                                               "capture_along_jaw", "capture_across_jaw",  "capture_angle", "grip_force",
                                               "finger_friction",   "closing_speed"};

void parse_gripper(const Parser& p, const YAML::Node& g, const std::string& gp, GripperModel& gr) {
  gr.palm_half_extents = p.vec3(g, gp, "palm_half_extents", gr.palm_half_extents, 1e-4, 1.0);
  gr.finger_half_extents = p.vec3(g, gp, "finger_half_extents", gr.finger_half_extents, 1e-4, 1.0);
  gr.max_opening = p.number(g, gp, "max_opening", gr.max_opening, 1e-3, 2.0);
  gr.finger_reach = p.number(g, gp, "finger_reach", gr.finger_reach, 0.0, 0.2);
  gr.capture_along_jaw = p.number(g, gp, "capture_along_jaw", gr.capture_along_jaw, 0.0, 0.5);
  gr.capture_across_jaw = p.number(g, gp, "capture_across_jaw", gr.capture_across_jaw, 0.0, 0.5);
  gr.capture_angle = p.number(g, gp, "capture_angle", gr.capture_angle, 0.0, M_PI);
  gr.grip_force = p.number(g, gp, "grip_force", gr.grip_force, 1e-3, 1e5);
  gr.finger_friction = p.number(g, gp, "finger_friction", gr.finger_friction, 0.01, 10.0);
  gr.closing_speed = p.number(g, gp, "closing_speed", gr.closing_speed, 1e-3, 10.0);
}

void parse_sensor(const Parser& p, const YAML::Node& n, SensorParams& s) {
  const std::string path = "sensor";
  p.check_keys(n, path, {"preset",        "emitter_offset",   "shadow",        "shadow_tolerance",  "grazing_dropout",
                         "grazing_start", "grazing_end",      "axial_noise",   "sigma_disparity",   "nguyen_model",
                         "lateral_noise", "sigma_lateral_px", "quantization",  "quantization_step", "edge_holes",
                         "edge_jump",     "specular",         "specular_cone", "outlier_rate",      "outlier_bias"});
  const SensorPreset preset = p.choice(n, path, "preset", SensorPreset::kLightSection,
                                       {{"ideal", SensorPreset::kIdeal},
                                        {"light-section", SensorPreset::kLightSection},
                                        {"kinect-like", SensorPreset::kKinectLike}});
  s = sensor_preset(preset);
  s.emitter_offset_C = p.vec3(n, path, "emitter_offset", s.emitter_offset_C, -2.0, 2.0);
  s.shadow = p.boolean(n, path, "shadow", s.shadow);
  s.shadow_tolerance = p.number(n, path, "shadow_tolerance", s.shadow_tolerance, 0.0, 0.1);
  s.grazing_dropout = p.boolean(n, path, "grazing_dropout", s.grazing_dropout);
  s.grazing_start = p.number(n, path, "grazing_start", s.grazing_start, 0.0, M_PI / 2);
  s.grazing_end = p.number(n, path, "grazing_end", s.grazing_end, 0.0, M_PI / 2);
  if (s.grazing_end < s.grazing_start) p.fail(n["grazing_end"], path + ".grazing_end", "must not be below grazing_start");
  s.axial_noise = p.boolean(n, path, "axial_noise", s.axial_noise);
  s.sigma_disparity = p.number(n, path, "sigma_disparity", s.sigma_disparity, 0.0, 10.0);
  s.nguyen_model = p.boolean(n, path, "nguyen_model", s.nguyen_model);
  s.lateral_noise = p.boolean(n, path, "lateral_noise", s.lateral_noise);
  s.sigma_lateral_px = p.number(n, path, "sigma_lateral_px", s.sigma_lateral_px, 0.0, 10.0);
  s.quantization = p.boolean(n, path, "quantization", s.quantization);
  s.quantization_step = p.number(n, path, "quantization_step", s.quantization_step, 1e-7, 0.05);
  s.edge_holes = p.boolean(n, path, "edge_holes", s.edge_holes);
  s.edge_jump = p.number(n, path, "edge_jump", s.edge_jump, 1e-4, 1.0);
  s.specular = p.boolean(n, path, "specular", s.specular);
  s.specular_cone = p.number(n, path, "specular_cone", s.specular_cone, 0.0, 1.0);
  s.outlier_rate = p.number(n, path, "outlier_rate", s.outlier_rate, 0.0, 0.5);
  s.outlier_bias = p.number(n, path, "outlier_bias", s.outlier_bias, 0.0, 0.5);
}

void parse_verification(const Parser& p, const YAML::Node& n, VerifyParams& v) {
  const std::string path = "recognition.verification";
  p.check_keys(n, path,
               {"sample_spacing", "coarse_spacing", "inlier_tolerance", "see_through_margin", "max_see_through", "min_samples",
                "min_inlier_fraction", "min_free_inlier_fraction", "min_inliers", "through_weight", "hidden_weight",
                "max_possible_see_through", "claim_cell_px", "rival_overlap", "self_occlusion", "view_directions",
                "max_outline_continuation", "min_outline_cells"});
  v.sample_spacing = p.number(n, path, "sample_spacing", v.sample_spacing, 5e-4, 0.05);
  v.coarse_spacing = p.number(n, path, "coarse_spacing", v.coarse_spacing, 5e-4, 0.1);
  v.inlier_tolerance = p.number(n, path, "inlier_tolerance", v.inlier_tolerance, 1e-5, 0.1);
  v.see_through_margin = p.number(n, path, "see_through_margin", v.see_through_margin, 1e-5, 0.1);
  v.max_see_through = p.number(n, path, "max_see_through", v.max_see_through, 0.0, 1.0);
  v.min_samples = p.integer(n, path, "min_samples", v.min_samples, 1, 100000);
  v.min_inlier_fraction = p.number(n, path, "min_inlier_fraction", v.min_inlier_fraction, 0.0, 1.0);
  v.min_free_inlier_fraction = p.number(n, path, "min_free_inlier_fraction", v.min_free_inlier_fraction, 0.0, 1.0);
  v.min_inliers = p.integer(n, path, "min_inliers", v.min_inliers, 1, 100000);
  v.through_weight = p.number(n, path, "through_weight", v.through_weight, 0.0, 100.0);
  v.hidden_weight = p.number(n, path, "hidden_weight", v.hidden_weight, 0.0, 100.0);
  v.max_possible_see_through = p.number(n, path, "max_possible_see_through", v.max_possible_see_through, 0.0, 1.0);
  v.claim_cell_px = p.integer(n, path, "claim_cell_px", v.claim_cell_px, 1, 64);
  v.rival_overlap = p.number(n, path, "rival_overlap", v.rival_overlap, 0.0, 1.0);
  v.self_occlusion = p.boolean(n, path, "self_occlusion", v.self_occlusion);
  v.view_directions = p.integer(n, path, "view_directions", v.view_directions, 6, 4096);
  v.max_outline_continuation = p.number(n, path, "max_outline_continuation", v.max_outline_continuation, 0.0, 1.0);
  v.min_outline_cells = p.integer(n, path, "min_outline_cells", v.min_outline_cells, 1, 100000);
}

void parse_low_peaks(const Parser& p, const YAML::Node& n, LowPeakParams& l) {
  const std::string path = "recognition.low_peaks";
  p.check_keys(n, path, {"min_votes", "max_see_through", "min_inlier_fraction", "min_measured_inliers", "min_facing_inliers"});
  l.min_votes = p.integer(n, path, "min_votes", l.min_votes, 1, 100000);
  l.max_see_through = p.number(n, path, "max_see_through", l.max_see_through, 0.0, 1.0);
  l.min_inlier_fraction = p.number(n, path, "min_inlier_fraction", l.min_inlier_fraction, 0.0, 1.0);
  l.min_measured_inliers = p.number(n, path, "min_measured_inliers", l.min_measured_inliers, 0.0, 1.0);
  l.min_facing_inliers = p.number(n, path, "min_facing_inliers", l.min_facing_inliers, 0.0, 1.0);
}

void parse_single_face(const Parser& p, const YAML::Node& n, FacePoseParams& f) {
  const std::string path = "recognition.single_face";
  p.check_keys(n, path,
               {"enabled", "min_fill", "slack", "min_share", "margin", "max_turn", "turn_step", "shift", "nudge",
                "max_nudge_see_through"});
  f.enabled = p.boolean(n, path, "enabled", f.enabled);
  f.min_fill = p.number(n, path, "min_fill", f.min_fill, 0.1, 1.0);
  f.slack = p.number(n, path, "slack", f.slack, 0.0, 0.1);
  f.min_share = p.number(n, path, "min_share", f.min_share, 0.0, 1.0);
  f.margin = p.number(n, path, "margin", f.margin, 0.0, 1e6);
  f.max_turn = p.number(n, path, "max_turn", f.max_turn, 0.0, 1.0);
  f.turn_step = p.number(n, path, "turn_step", f.turn_step, 1e-3, 1.0);
  f.shift = p.number(n, path, "shift", f.shift, 0.0, 0.05);
  f.nudge = p.number(n, path, "nudge", f.nudge, 0.0, 0.05);
  f.max_nudge_see_through = p.number(n, path, "max_nudge_see_through", f.max_nudge_see_through, 1.0, 100.0);
}

void parse_pose_search(const Parser& p, const YAML::Node& n, PoseSearchParams& s) {
  const std::string path = "recognition.search";
  p.check_keys(n, path,
               {"line_step", "max_line_steps", "twin_margin", "reference_spacing", "symmetry_tolerance", "min_near_symmetry"});
  s.line_step = p.number(n, path, "line_step", s.line_step, 1e-4, 0.1);
  s.max_line_steps = p.integer(n, path, "max_line_steps", s.max_line_steps, 1, 10000);
  s.twin_margin = p.number(n, path, "twin_margin", s.twin_margin, 0.0, 1e6);
  s.reference_spacing = p.number(n, path, "reference_spacing", s.reference_spacing, 2e-4, 0.05);
  s.symmetry_tolerance = p.number(n, path, "symmetry_tolerance", s.symmetry_tolerance, 1e-5, 0.1);
  s.min_near_symmetry = p.number(n, path, "min_near_symmetry", s.min_near_symmetry, 0.0, 1.0);
}

void parse_point_pairs(const Parser& p, const YAML::Node& n, PointPairParams& q) {
  const std::string path = "recognition.point_pairs";
  p.check_keys(n, path,
               {"enabled", "sampling", "angle_bins", "reference_step", "min_votes", "high_threshold", "low_threshold",
                "cluster_fraction", "icp_iterations"});
  q.enabled = p.boolean(n, path, "enabled", q.enabled);
  q.sampling = p.number(n, path, "sampling", q.sampling, 0.01, 0.5);
  q.angle_bins = p.integer(n, path, "angle_bins", q.angle_bins, 4, 64);
  q.reference_step = p.integer(n, path, "reference_step", q.reference_step, 1, 1000);
  q.min_votes = p.integer(n, path, "min_votes", q.min_votes, 1, 65535);
  q.high_threshold = p.integer(n, path, "high_threshold", q.high_threshold, 1, 100000);
  q.low_threshold = p.integer(n, path, "low_threshold", q.low_threshold, 1, 100000);
  if (q.low_threshold > q.high_threshold)
    p.fail(n["low_threshold"], path + ".low_threshold",
           "must not exceed high_threshold (" + std::to_string(q.high_threshold) + ")");
  q.cluster_fraction = p.number(n, path, "cluster_fraction", q.cluster_fraction, 0.01, 1.0);
  q.icp_iterations = p.integer(n, path, "icp_iterations", q.icp_iterations, 0, 100);
}

void parse_recognition(const Parser& p, const YAML::Node& n, RecognitionParams& r) {
  const std::string path = "recognition";
  p.check_keys(n, path, {"normal_radius_px", "plane_angle_tol", "plane_distance_tol", "min_region_pixels", "min_plane_area",
                         "cylinders",        "pair_angle_tol",  "size_tolerance",     "max_pair_distance", "hough_bin",
                         "high_threshold",   "low_threshold",   "cluster_radius",     "possible_interval", "conflict_tolerance",
                         "refine",           "verify",          "verification",       "low_peaks",         "single_face",
                         "search",           "point_pairs"});
  r.normal_radius_px = p.number(n, path, "normal_radius_px", r.normal_radius_px, 1, 20);
  r.plane_angle_tol = p.number(n, path, "plane_angle_tol", r.plane_angle_tol, 1e-3, 1.0);
  r.plane_distance_tol = p.number(n, path, "plane_distance_tol", r.plane_distance_tol, 1e-5, 0.1);
  r.min_region_pixels = p.integer(n, path, "min_region_pixels", r.min_region_pixels, 3, 1000000);
  r.min_plane_area = p.number(n, path, "min_plane_area", r.min_plane_area, 0.0, 1.0);
  r.cylinders = p.boolean(n, path, "cylinders", r.cylinders);
  r.pair_angle_tol = p.number(n, path, "pair_angle_tol", r.pair_angle_tol, 1e-3, 1.0);
  r.size_tolerance = p.number(n, path, "size_tolerance", r.size_tolerance, 1.0, 10.0);
  r.max_pair_distance = p.number(n, path, "max_pair_distance", r.max_pair_distance, 0.0, 10.0);
  r.hough_bin = p.number(n, path, "hough_bin", r.hough_bin, 0.005, 1.0);
  r.high_threshold = p.integer(n, path, "high_threshold", r.high_threshold, 1, 100000);
  r.low_threshold = p.integer(n, path, "low_threshold", r.low_threshold, 1, 100000);
  if (r.low_threshold > r.high_threshold)
    p.fail(n["low_threshold"], path + ".low_threshold",
           "must not exceed high_threshold (" + std::to_string(r.high_threshold) + ")");
  r.cluster_radius = p.number(n, path, "cluster_radius", r.cluster_radius, 1e-4, 1.0);
  r.possible_interval = p.number(n, path, "possible_interval", r.possible_interval, 1e-3, 1.0);
  r.conflict_tolerance = p.number(n, path, "conflict_tolerance", r.conflict_tolerance, 1e-4, 1.0);
  r.refine = p.boolean(n, path, "refine", r.refine);
  r.verify = p.boolean(n, path, "verify", r.verify);
  if (n["verification"].IsDefined()) parse_verification(p, n["verification"], r.verification);
  if (n["low_peaks"].IsDefined()) parse_low_peaks(p, n["low_peaks"], r.low_peaks);
  if (n["single_face"].IsDefined()) parse_single_face(p, n["single_face"], r.single_face);
  if (n["search"].IsDefined()) parse_pose_search(p, n["search"], r.search);
  if (n["point_pairs"].IsDefined()) parse_point_pairs(p, n["point_pairs"], r.point_pairs);
}

void parse_planning(const Parser& p, const YAML::Node& n, PlanningParams& pl) {
  const std::string path = "planning";
  p.check_keys(n, path,
               {"condition", "arm", "robot", "robot_base", "gripper", "approach_height", "lift_height", "sample_step",
                "box_inflation", "possible_inflation", "approach_rotations", "approach_rotation_step"});
  pl.condition = p.choice(
      n, path, "condition", pl.condition,
      {{"known", Condition::kKnown}, {"detected", Condition::kDetected}, {"detected+possible", Condition::kDetectedPossible}});
  pl.arm = p.boolean(n, path, "arm", pl.arm);
  if (n["robot"].IsDefined()) pl.robot_urdf = p.file(n, path, "robot");
  if (n["robot_base"].IsDefined()) pl.X_WRobotBase = parse_pose(p, n["robot_base"], path + ".robot_base");
  if (n["gripper"].IsDefined()) {
    const YAML::Node g = n["gripper"];
    const std::string gp = path + ".gripper";
    p.check_keys(g, gp, kGripperKeys);
    parse_gripper(p, g, gp, pl.gripper);
  }
  pl.approach_height = p.number(n, path, "approach_height", pl.approach_height, 0.0, 2.0);
  pl.lift_height = p.number(n, path, "lift_height", pl.lift_height, 0.0, 2.0);
  pl.sample_step = p.number(n, path, "sample_step", pl.sample_step, 1e-4, 0.002);
  pl.box_inflation = p.number(n, path, "box_inflation", pl.box_inflation, 0.0, 0.1);
  pl.possible_inflation = p.number(n, path, "possible_inflation", pl.possible_inflation, 0.0, 0.1);
  pl.approach_rotations = p.integer(n, path, "approach_rotations", pl.approach_rotations, 0, 8);
  pl.approach_rotation_step = p.number(n, path, "approach_rotation_step", pl.approach_rotation_step, 0.0, M_PI / 4);
}

void parse_execution(const Parser& p, const YAML::Node& n, ExecutionParams& e) {
  const std::string path = "execution";
  p.check_keys(n, path, {"mode", "lift_speed", "lift_acceleration"});
  e.mode = p.choice(n, path, "mode", e.mode, {{"physical", ExecutionMode::kPhysical}, {"kinematic", ExecutionMode::kKinematic}});
  e.lift_speed = p.number(n, path, "lift_speed", e.lift_speed, 1e-3, 10.0);
  e.lift_acceleration = p.number(n, path, "lift_acceleration", e.lift_acceleration, 1e-2, 100.0);
}

void parse_drop(const Parser& p, const YAML::Node& n, const Scene& scene, DropParams& d) {
  const std::string path = "drop";
  p.check_keys(n, path,
               {"layout", "placed", "drop_height", "wave_size", "time_step", "settle_linear", "settle_angular", "settle_window",
                "max_time", "friction", "restitution", "margin", "decompose"});
  d.layout = p.choice(n, path, "layout", d.layout,
                      {{"heap", LayoutKind::kHeap}, {"paper-sim", LayoutKind::kPaperSim}, {"explicit", LayoutKind::kExplicit}});
  if (n["placed"].IsDefined()) {
    const YAML::Node list = n["placed"];
    if (!list.IsSequence()) p.fail(list, path + ".placed", "expected a list of {object, position, rpy}");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string ip = path + ".placed[" + std::to_string(i) + "]";
      p.check_keys(list[i], ip, {"object", "position", "rpy"});
      PlacedObject placed;
      placed.spec = p.integer(list[i], ip, "object", 0, 0, static_cast<int>(scene.objects.size()) - 1);
      YAML::Node pose;
      pose["position"] = list[i]["position"];
      if (list[i]["rpy"].IsDefined()) pose["rpy"] = list[i]["rpy"];
      if (!list[i]["position"].IsDefined()) p.fail(list[i], ip + ".position", "missing (expected [x, y, z] in metres)");
      placed.X_WO = pose_from_xyz_rpy(p.vec3(list[i], ip, "position", Eigen::Vector3d::Zero(), -100, 100),
                                      p.vec3(list[i], ip, "rpy", Eigen::Vector3d::Zero(), -10.0, 10.0));
      d.placed.push_back(placed);
    }
  }
  if (d.layout == LayoutKind::kExplicit && d.placed.empty())
    p.fail(n, path + ".placed", "layout 'explicit' needs at least one placed object");
  d.drop_height = p.number(n, path, "drop_height", d.drop_height, 0.0, 5.0);
  d.wave_size = p.integer(n, path, "wave_size", d.wave_size, 1, 10000);
  d.time_step = p.number(n, path, "time_step", d.time_step, 1e-4, 0.05);
  d.settle_linear = p.number(n, path, "settle_linear", d.settle_linear, 1e-6, 10.0);
  d.settle_angular = p.number(n, path, "settle_angular", d.settle_angular, 1e-6, 100.0);
  d.settle_window = p.number(n, path, "settle_window", d.settle_window, 0.0, 10.0);
  d.max_time = p.number(n, path, "max_time", d.max_time, 0.0, 600.0);
  d.friction = p.number(n, path, "friction", d.friction, 0.0, 10.0);
  d.restitution = p.number(n, path, "restitution", d.restitution, 0.0, 1.0);
  d.margin = p.number(n, path, "margin", d.margin, 0.0, 0.05);
  d.decompose = p.boolean(n, path, "decompose", d.decompose);
}

}  // namespace

Scene parse_scene(const std::string& yaml_text, const std::filesystem::path& source) {
  const Parser p(source);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source.string() + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw InputError(source.string() + ": expected a YAML mapping at the top level (name, seed, bin, objects, ...)");
  p.check_keys(root, "",
               {"name", "seed", "bin", "objects", "camera", "sensor", "drop", "recognition", "planning", "execution", "loop"});
  Scene scene;
  scene.source = source;
  scene.name = p.text(root, "", "name", source.stem().string());
  if (root["seed"].IsDefined()) {
    unsigned long long seed = 0;
    if (!root["seed"].IsScalar() || !YAML::convert<unsigned long long>::decode(root["seed"], seed) ||
        root["seed"].Scalar()[0] == '-')
      p.fail(root["seed"], "seed", "expected a non-negative integer, got '" + Parser::scalar_text(root["seed"]) + "'");
    scene.seed = seed;
  }
  if (root["bin"].IsDefined()) {
    const YAML::Node b = root["bin"];
    p.check_keys(b, "bin", {"inner_size", "wall_thickness", "mesh", "scale", "pose"});
    scene.bin.inner_size = p.vec3(b, "bin", "inner_size", scene.bin.inner_size, 0.01, 10.0);
    scene.bin.wall_thickness = p.number(b, "bin", "wall_thickness", scene.bin.wall_thickness, 0.001, 1.0);
    if (b["mesh"].IsDefined()) {
      scene.bin.mesh = p.file(b, "bin", "mesh");
      scene.bin.mesh_scale = p.number(b, "bin", "scale", scene.bin.mesh_scale, 1e-6, 1000.0);
      if (b["pose"].IsDefined()) scene.bin.X_WB = parse_pose(p, b["pose"], "bin.pose");
    } else {
      for (const char* key : {"scale", "pose"}) {
        if (b[key].IsDefined()) p.fail(b[key], std::string("bin.") + key, "only valid with bin.mesh (a mesh bin)");
      }
    }
  }
  const YAML::Node objects = root["objects"];
  if (!objects.IsDefined()) p.fail(root, "objects", "missing (expected a list of {model, count})");
  if (!objects.IsSequence() || objects.size() == 0) p.fail(objects, "objects", "expected a non-empty list of {model, count}");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string ip = "objects[" + std::to_string(i) + "]";
    p.check_keys(objects[i], ip, {"model", "count"});
    ObjectSpec spec;
    spec.model = p.file(objects[i], ip, "model");
    spec.count = p.integer(objects[i], ip, "count", 1, 1, 1000);
    scene.objects.push_back(spec);
  }
  if (root["camera"].IsDefined()) {
    const YAML::Node c = root["camera"];
    p.check_keys(c, "camera", {"width", "height", "fx", "fy", "cx", "cy", "position"});
    auto& K = scene.camera.intrinsics;
    K.width = p.integer(c, "camera", "width", K.width, 1, 16384);
    K.height = p.integer(c, "camera", "height", K.height, 1, 16384);
    // Default principal point: the image centre for the given size.
    K.cx = (K.width - 1) / 2.0;
    K.cy = (K.height - 1) / 2.0;
    K.fx = p.number(c, "camera", "fx", K.fx, 1.0, 1e6);
    K.fy = p.number(c, "camera", "fy", K.fy, 1.0, 1e6);
    K.cx = p.number(c, "camera", "cx", K.cx, -0.5, K.width - 0.5);
    K.cy = p.number(c, "camera", "cy", K.cy, -0.5, K.height - 0.5);
    scene.camera.position_W = p.vec3(c, "camera", "position", scene.camera.position_W, -100, 100);
    if (scene.camera.position_W.z() <= scene.bin.inner_size.z())
      p.fail(c["position"], "camera.position",
             "the camera must be above the bin rim (z > " + Parser::fmt(scene.bin.inner_size.z()) + " m)");
  }
  if (root["sensor"].IsDefined()) parse_sensor(p, root["sensor"], scene.sensor);
  if (root["drop"].IsDefined()) parse_drop(p, root["drop"], scene, scene.drop);
  if (root["recognition"].IsDefined()) parse_recognition(p, root["recognition"], scene.recognition);
  if (root["planning"].IsDefined()) parse_planning(p, root["planning"], scene.planning);
  if (root["execution"].IsDefined()) parse_execution(p, root["execution"], scene.execution);
  if (root["loop"].IsDefined()) {
    const YAML::Node l = root["loop"];
    p.check_keys(l, "loop", {"max_attempts", "max_consecutive_failures", "max_shakes", "shake_speed"});
    scene.loop.max_attempts = p.integer(l, "loop", "max_attempts", scene.loop.max_attempts, 1, 100000);
    scene.loop.max_consecutive_failures =
        p.integer(l, "loop", "max_consecutive_failures", scene.loop.max_consecutive_failures, 1, 100000);
    scene.loop.max_shakes = p.integer(l, "loop", "max_shakes", scene.loop.max_shakes, 0, 100000);
    scene.loop.shake_speed = p.number(l, "loop", "shake_speed", scene.loop.shake_speed, 0.0, 5.0);
  }
  return scene;
}

GripperFile load_gripper_file(const std::filesystem::path& path) {
  std::error_code ec;
  require_input(std::filesystem::is_regular_file(path, ec), path.string() + ": gripper file not found");
  const Parser p(path);
  YAML::Node root;
  try {
    root = YAML::Load(read_text_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw InputError(path.string() + ": expected a YAML mapping of gripper keys (max_opening, finger_half_extents, ...)");
  std::vector<const char*> keys = kGripperKeys;
  keys.push_back("clearance");
  p.check_keys(root, "", keys);
  GripperFile file;
  parse_gripper(p, root, "", file.gripper);
  if (root["clearance"].IsDefined()) file.clearance = p.number(root, "", "clearance", 0.01, 0.0, 1.0);
  return file;
}

Scene load_scene(const std::filesystem::path& path) {
  std::error_code ec;
  require_input(std::filesystem::is_regular_file(path, ec), path.string() + ": scene file not found");
  return parse_scene(read_text_file(path), path);
}

}  // namespace binpick
