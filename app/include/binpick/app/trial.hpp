// One bin-picking trial in closed loop (DESIGN.md §8): drop -> { render -> recognize -> plan ->
// execute -> resettle } until the bin is empty, K consecutive failures, no safe pick, or the
// attempt limit. Records are JSON so trials can stream them and summaries can be recomputed.
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/planning/robot_model.hpp"
#include "binpick/recognition/recognize.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace binpick::sim {
class PhysicsModel;
}

namespace binpick::app {

using Json = nlohmann::ordered_json;

/// What every trial of a batch shares, loaded and compiled once, read-only across trials and
/// threads: the scene, its models (one per scene.objects entry), the models compiled for
/// recognition with the scene's parameters, their physics (shapes shared by every trial's World)
/// and the robot (when the arm is on).
struct TrialContext {
  Scene scene;
  std::vector<ObjectModel> models;
  std::vector<recognition::RecognitionModel> recognition_models;
  /// Null in a build without the simulator, or when a context is put together by hand (a trial
  /// then compiles its own).
  std::shared_ptr<const sim::PhysicsModel> physics;
  std::optional<planning::RobotModel> robot;
};

/// Loads the models and the robot a scene refers to and compiles the models' physics. Throws
/// InputError for bad files and for models the simulator cannot use (no mass, no convex parts).
TrialContext load_context(const Scene& scene);

struct TrialOptions {
  std::optional<Condition> condition;             ///< overrides scene.planning.condition
  std::optional<ExecutionMode> mode;              ///< overrides scene.execution.mode
  std::filesystem::path image_dir;                ///< first frame's pictures go here (empty = none)
  std::function<void(const Json& pick)> on_pick;  ///< called after every attempt (for `run`)
  /// A BOP dataset folder (bop.hpp): the trial becomes its scene test/NNNNNN (NNNNNN = trial
  /// index), each frame of the loop an image; empty = no export. Written in full when the trial
  /// ends (bop::WriteError naming the file on a failed write).
  std::filesystem::path bop_dir;
};

/// A trial's deterministic record (identical for the same seed and build) and its wall-clock
/// timings, which are kept apart so that logs compare bit for bit.
struct TrialOutput {
  Json record;
  Json timings;
};

/// What one worker keeps across the trials it runs (MuJoCo's model/data split): the range finder
/// with the scene's meshes uploaded and its shaders compiled once instead of once per trial, and
/// the frame, depth and recognition buffers. Trials give the same records with or without one.
/// Use each from one thread.
class TrialWorkspace {
 public:
  /// @throws std::runtime_error when the range finder's GL context cannot be created.
  explicit TrialWorkspace(const TrialContext& context);
  ~TrialWorkspace();
  TrialWorkspace(const TrialWorkspace&) = delete;
  TrialWorkspace& operator=(const TrialWorkspace&) = delete;

  struct Impl;
  [[nodiscard]] Impl& impl() { return *impl_; }
  [[nodiscard]] const TrialContext& context() const;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Runs trial `trial` of master seed `seed`: its random streams are (seed, trial, name) only.
/// `workspace` (built for this context) is reused when given; otherwise the trial builds its own.
TrialOutput run_trial(const TrialContext& context, std::uint64_t seed, std::uint64_t trial, const TrialOptions& options,
                      TrialWorkspace* workspace = nullptr);

}  // namespace binpick::app
