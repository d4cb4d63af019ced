#include "binpick/core/scene.hpp"

#include "binpick/core/pick_plan.hpp"

namespace binpick {

const char* to_string(Condition condition) {
  switch (condition) {
    case Condition::kKnown:
      return "known";
    case Condition::kDetected:
      return "detected";
    case Condition::kDetectedPossible:
      return "detected+possible";
  }
  return "?";
}

const char* to_string(ExecutionMode mode) { return mode == ExecutionMode::kPhysical ? "physical" : "kinematic"; }

const char* to_string(BoxKind kind) {
  switch (kind) {
    case BoxKind::kReliable:
      return "detected";
    case BoxKind::kUncertain:
      return "possible";
    case BoxKind::kKnown:
      return "known";
    case BoxKind::kBin:
      return "bin";
  }
  return "?";
}

Camera Scene::make_camera() const {
  Camera camera;
  camera.intrinsics = this->camera.intrinsics;
  camera.X_WC = camera_pose_looking_down(this->camera.position_W);
  return camera;
}

int Scene::object_count() const {
  if (drop.layout == LayoutKind::kExplicit) return static_cast<int>(drop.placed.size());
  int n = 0;
  for (const auto& spec : objects) n += spec.count;
  return n;
}

SensorParams sensor_preset(SensorPreset preset) {
  SensorParams p;  // the light-section defaults
  p.preset = preset;
  switch (preset) {
    case SensorPreset::kLightSection:
      break;
    case SensorPreset::kIdeal:
      p.shadow = p.grazing_dropout = p.axial_noise = p.lateral_noise = p.quantization = p.edge_holes = p.specular = false;
      p.outlier_rate = 0.0;
      break;
    case SensorPreset::kKinectLike:
      // Structured-light consumer sensor (Nguyen, Izadi, Lovell 2012): ~1.5 mm axial σ at 1 m,
      // 75 mm baseline, disparity steps of 1/8 px, more lateral jitter and edge loss.
      p.emitter_offset_C = Eigen::Vector3d(0.075, 0.0, 0.0);
      p.nguyen_model = true;
      p.sigma_lateral_px = 0.8;
      p.quantization_step = 0.001;
      p.edge_jump = 0.006;
      p.specular = false;
      p.outlier_rate = 0.002;
      break;
  }
  return p;
}

}  // namespace binpick
