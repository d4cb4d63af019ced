// The scene description (an immutable model): bin, objects, camera, sensor model, drop, layout,
// recognition, planning, execution and loop parameters. Every default lives in these structs
// (recognition's in recognition_params.hpp, execution's in execution.hpp), documented in
// scenes/README.md; load_scene() validates a YAML file against them.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/execution.hpp"
#include "binpick/core/geometry.hpp"
#include "binpick/core/gripper.hpp"
#include "binpick/core/recognition_params.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick {

struct BinParams {
  Eigen::Vector3d inner_size{0.40, 0.30, 0.20};  ///< x, y, height (m); floor centre = world origin
  double wall_thickness = 0.01;
  /// Optional static triangle-mesh bin (resolved relative to the scene file); empty = the box bin
  /// above. inner_size still bounds the drop region and the "left the bin" test.
  std::filesystem::path mesh;
  double mesh_scale = 1.0;       ///< mesh units to metres (0.001 for a file in mm)
  Pose X_WB = Pose::Identity();  ///< pose of the mesh's frame in the world
};

struct ObjectSpec {
  std::filesystem::path model;  ///< model file (YAML), resolved relative to the scene file
  int count = 1;
};

/// Explicit pose of one object (layout: explicit).
struct PlacedObject {
  int spec = 0;  ///< index into objects
  Pose X_WO = Pose::Identity();
};

enum class LayoutKind { kHeap, kPaperSim, kExplicit };

struct DropParams {
  LayoutKind layout = LayoutKind::kHeap;
  std::vector<PlacedObject> placed;  ///< for kExplicit
  double drop_height = 0.25;         ///< lowest spawn height above the floor (m)
  int wave_size = 25;                ///< objects spawned per wave
  double time_step = 1.0 / 240.0;    ///< s, fixed
  double settle_linear = 0.005;      ///< m/s, all bodies slower than this ...
  double settle_angular = 0.1;       ///< rad/s ...
  double settle_window = 0.25;       ///< ... for this long (s)
  double max_time = 10.0;            ///< s of simulated time at most
  double friction = 0.6;
  double restitution = 0.05;
  double margin = 0.001;  ///< collision margin (m)
  bool decompose = true;  ///< convex decomposition when the model has no parts
};

enum class SensorPreset { kIdeal, kLightSection, kKinectLike };

/// Range-finder model (DESIGN.md §4). Each effect can be switched off.
struct SensorParams {
  SensorPreset preset = SensorPreset::kLightSection;
  Eigen::Vector3d emitter_offset_C{0.2, 0.0, 0.0};  ///< emitter position in the camera frame (m)
  bool shadow = true;
  double shadow_tolerance = 0.002;  ///< m
  bool grazing_dropout = true;
  double grazing_start = 1.047;  ///< rad (60°): dropout probability 0 ...
  double grazing_end = 1.396;    ///< rad (80°): ... rising to 1
  bool axial_noise = true;
  double sigma_disparity = 0.05;  ///< px: σz = z²·σd/(f·b)
  bool nguyen_model = false;      ///< Kinect-like: σz = 0.0012 + 0.0019 (z-0.4)² + angle term
  bool lateral_noise = true;
  double sigma_lateral_px = 0.15;
  bool quantization = true;
  double quantization_step = 0.0001;  ///< m (sensor LSB)
  bool edge_holes = true;
  double edge_jump = 0.01;  ///< m: depth jump treated as a discontinuity
  bool specular = true;
  double specular_cone = 0.05;  ///< rad: near-mirror configurations drop out
  double outlier_rate = 0.001;  ///< fraction of pixels ...
  double outlier_bias = 0.005;  ///< ... moved by a positive bias (m)
};

struct CameraParams {
  CameraIntrinsics intrinsics;
  Eigen::Vector3d position_W{0.0, 0.0, 1.0};  ///< camera looks straight down from here
};

enum class Condition { kKnown, kDetected, kDetectedPossible };
const char* to_string(Condition condition);

struct PlanningParams {
  Condition condition = Condition::kDetectedPossible;
  GripperModel gripper;
  bool arm = true;
  std::filesystem::path robot_urdf;  ///< empty = models/arm/arm.urdf
  Pose X_WRobotBase = pose_from_xyz_rpy({0.0, -0.45, 0.0}, {0.0, 0.0, 0.0});
  double approach_height = 0.25;  ///< m above the grasp pose where the line starts
  double lift_height = 0.25;      ///< m
  double sample_step = 0.002;     ///< m between collision samples (≤ 2 mm)
  double box_inflation = 0.0;     ///< m added to every box
  double possible_inflation = 0.0;  ///< m added to the uncertain boxes of possible objects, on top of box_inflation
  /// Approach directions tried per grasp: the one closest to straight down, then turned about the
  /// jaw axis by ±k·approach_rotation_step for k = 1..approach_rotations (a line leaning away
  /// from a wall or a neighbour), each still a straight line at constant orientation.
  int approach_rotations = 2;
  double approach_rotation_step = 0.349;  ///< rad (20°)
};

struct LoopParams {
  int max_attempts = 40;
  int max_consecutive_failures = 3;
  /// When a frame has no safe pick, the bin may be shaken (every object in it given a random
  /// horizontal push of shake_speed, then the pile resettles) and looked at again, at most
  /// max_shakes times per trial; 0 = the trial ends at the first frame with no safe pick.
  int max_shakes = 0;
  double shake_speed = 0.3;  ///< m/s
};

struct Scene {
  std::filesystem::path source;  ///< the file it was loaded from (empty = embedded default)
  std::string name = "scene";
  std::uint64_t seed = 1;
  BinParams bin;
  std::vector<ObjectSpec> objects;
  CameraParams camera;
  SensorParams sensor;
  DropParams drop;
  RecognitionParams recognition;
  PlanningParams planning;
  ExecutionParams execution;
  LoopParams loop;
  [[nodiscard]] Camera make_camera() const;
  [[nodiscard]] int object_count() const;
};

/// Loads and validates a scene file. Unknown keys, wrong types, out-of-range values and missing
/// files throw InputError("<file>:<line>: key '<key>': <what is expected>").
Scene load_scene(const std::filesystem::path& path);
/// Parses scene YAML text; `source` names it in messages and anchors relative paths.
Scene parse_scene(const std::string& yaml_text, const std::filesystem::path& source);

/// A gripper file (`binpick model --gripper`): the keys of a scene's planning.gripper at the top
/// level, plus what grasp synthesis needs beyond the gripper's shape.
struct GripperFile {
  GripperModel gripper;
  std::optional<double> clearance;  ///< m the jaws open beyond the contact distance
};

/// Loads and validates a gripper file; unknown keys, wrong types and values out of range throw
/// InputError("<file>:<line>: key '<key>': <what is expected>").
GripperFile load_gripper_file(const std::filesystem::path& path);

/// Applies a sensor preset's values (ideal: every effect off).
SensorParams sensor_preset(SensorPreset preset);

}  // namespace binpick
