// The subcommands behind the CLI, as functions over plain option structs (testable without argv).
#pragma once

#include "binpick/app/batch.hpp"
#include "binpick/core/scene.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick::app {

/// The scene at `path`, or the embedded default scene (20 castings) when `path` is empty.
Scene load_scene_or_default(const std::string& path);

/// The same scene with `overrides` applied: each "KEY=VALUE", KEY a path of mapping keys and list
/// indices (planning.box_inflation, objects[0].count), VALUE YAML ([0.6, 0.5, 0.2], ideal, 3). The
/// result is validated like a scene file; bad overrides are InputErrors naming them. With
/// `yaml_text`, the YAML the scene was parsed from when it is not the file's (the edited text, or
/// the embedded default scene), else empty.
Scene load_scene_with_overrides(const std::string& path, const std::vector<std::string>& overrides,
                                std::string* yaml_text = nullptr);

/// `binpick validate`: loads the scene, its models and robot; prints a one-line verdict.
int validate_scene_files(const std::string& scene_path);

struct ModelCommand {
  std::string mesh;             ///< a mesh, or a model file to extract again with what it declares
  std::optional<double> scale;  ///< mesh units to metres (mesh only; default 1)
  std::string name;             ///< default: the mesh's stem, or the model file's name
  std::string out;
  // Grasp synthesis: the gripper from a file (a scene's planning.gripper keys, plus friction and
  // clearance), then each flag given overrides it.
  std::string gripper;
  std::optional<double> max_opening, friction, clearance;
  std::optional<int> max_grasps;
  bool no_grasps = false;
};
int run_model_command(const ModelCommand& command);

struct RecognizeCommand {
  std::string depth, camera, gt, scene, out;
  std::vector<std::string> models;
  // A BOP dataset instead of one image (run_recognize_bop_command).
  std::string bop;
  std::string split = "test";
  std::optional<int> bop_scene;
};
int run_recognize_command(const RecognizeCommand& command);
/// `recognize --bop DATASET [--split S] [--bop-scene N] --model M...`: recognition on every image
/// of DATASET/S (depth/ + scene_camera.json), a model named obj_NNNNNN posing obj_id NNNNNN and any
/// other model k obj_id k + 1; writes the BOP results
/// CSV (time = recognition's own time per image) to OUT/binpick_results.csv, and with
/// scene_gt.json present prints binpick's evaluation (visibility from scene_gt_info.json).
int run_recognize_bop_command(const RecognizeCommand& command);

struct RenderCommand {
  std::string scene, out;
  std::string bop;  ///< BOP dataset folder (bop.hpp): the frame as scene 0, image 0; empty = none
  std::optional<std::uint64_t> seed;
};
int run_render_command(const RenderCommand& command);

struct RunCommand {
  std::string scene;
  std::string out = "binpick-run";
  std::optional<std::uint64_t> seed;
  std::uint64_t trial = 0;
  std::optional<Condition> condition;
  std::optional<ExecutionMode> mode;
};
int run_run_command(const RunCommand& command);

struct BatchCommand {
  std::string scene;
  std::optional<std::uint64_t> seed;
  BatchOptions options;
  bool gate = false;
  double min_success = 0.0;
};
int run_batch_command(const BatchCommand& command);

/// 1 (after a line on stderr saying how many) when the summary counts trials that failed with a
/// runtime error, else 0.
int report_failed_trials(const Json& summary);

/// `binpick merge DIR... --out OUT` (batch.hpp merge_shards): prints the merged summary; exit 1
/// when the batch has failed trials.
struct MergeCommand {
  std::vector<std::string> shards;
  std::string out;
};
int run_merge_command(const MergeCommand& command);

struct PaperCommand {
  std::string scene;  ///< empty = the experiment's own scene
  std::string out = "binpick-paper";
  int seeds = 10;   ///< sim20: seeds
  int trials = 20;  ///< conditions: trials per condition
  int jobs = 1;
  // conditions only:
  std::optional<std::uint64_t> seed;   ///< master seed of every condition's trials (default: the scene's)
  std::vector<Condition> conditions;   ///< empty = known, detected, detected+possible
  std::vector<std::string> overrides;  ///< scene keys set as KEY=VALUE (load_scene_with_overrides)
  bool images = true;                  ///< one trial's first-frame pictures per condition
  bool resume = false;                 ///< continue interrupted batches in `out`
  std::optional<ExecutionMode> mode;   ///< conditions: overrides scene.execution.mode
};
/// §7: the 20-object simulation over `seeds` seeds, the paper's numbers beside ours, Fig. 6 analogue.
int run_paper_sim20_command(const PaperCommand& command);
/// Figs. 7–9: the environment-information conditions over the same `trials` trials each, with the
/// paired comparison of detected+possible against detected; writes DIR/conditions.{md,json}.
int run_paper_conditions_command(const PaperCommand& command);
/// §8: three castings, object 3 hidden below objects 1 and 2; returns 0 when the paper's result
/// holds (object 1 rejected because of a possible object where object 3 lies, object 2 picked).
int run_paper_experiment_command(const PaperCommand& command);

}  // namespace binpick::app
