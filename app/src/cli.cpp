// `binpick` subcommands. Exit codes: 0 ok, 2 bad input (one line naming the file/key/value),
// 1 runtime failure (or a gate below its threshold).
#include "binpick/app/cli.hpp"

#include "binpick/app/batch.hpp"
#include "binpick/app/commands.hpp"
#include "binpick/app/default_scene.hpp"  // generated from scenes/default.yaml
#include "binpick/core/error.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/core/source_paths.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <string>

namespace binpick::app {
namespace {

#ifdef BINPICK_WITH_SIM
std::optional<Condition> parse_condition(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == "known") return Condition::kKnown;
  if (text == "detected") return Condition::kDetected;
  if (text == "detected+possible") return Condition::kDetectedPossible;
  throw InputError("--condition: expected known, detected or detected+possible, got '" + text + "'");
}

std::optional<ExecutionMode> parse_mode(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == "physical") return ExecutionMode::kPhysical;
  if (text == "kinematic") return ExecutionMode::kKinematic;
  throw InputError("--mode: expected physical or kinematic, got '" + text + "'");
}
#endif

}  // namespace

Scene load_scene_or_default(const std::string& path) {
  if (path.empty()) return parse_scene(kDefaultSceneYaml, std::filesystem::path(BINPICK_SOURCE_DIR) / "scenes/default.yaml");
  return load_scene(path);
}

int run_cli(int argc, char** argv) {
  CLI::App cli{
      "binpick: a headless, physics-based bin-picking simulator\n"
      "(Hough-space object recognition tightly coupled with path planning)"};
  cli.set_version_flag("--version", std::string("binpick ") + BINPICK_VERSION);
  cli.require_subcommand(1);
  bool verbose = false;
  cli.add_flag("-v,--verbose", verbose, "log progress details");

  std::string scene_path;
  auto* validate = cli.add_subcommand("validate", "Load and check a scene and every file it refers to (models, robot)");
  validate->add_option("scene", scene_path, "scene YAML file")->required();

  ModelCommand model_cmd;
  auto* model = cli.add_subcommand(
      "model", "Extract an object model (planes, cylinders, pairs, box, symmetries, ranked grasps) from a mesh");
  model
      ->add_option("mesh", model_cmd.mesh,
                   "mesh file (STL, OBJ, PLY, DAE), or a model file (YAML) to extract again with what it declares")
      ->required();
  model->add_option("--scale", model_cmd.scale, "unit scale to metres (0.001 for a mesh in mm; mesh only)")
      ->check(CLI::PositiveNumber);
  model->add_option("--name", model_cmd.name, "model name (default: the mesh's stem or the model file's name)");
  model->add_option("--out", model_cmd.out, "model file to write (YAML)");
  model->add_option("--gripper", model_cmd.gripper,
                    "gripper file (YAML: a scene's planning.gripper keys, plus clearance) for grasp synthesis");
  double max_opening = 0, friction = 0, clearance = 0;
  int max_grasps = 0;
  auto* max_opening_opt = model->add_option("--max-opening", max_opening, "m, the jaws' largest opening (default 0.16)")
                              ->check(CLI::Range(0.001, 2.0));
  auto* friction_opt =
      model->add_option("--friction", friction, "finger_friction: friction between finger pads and part (default 0.5)")
          ->check(CLI::Range(0.01, 10.0));
  auto* clearance_opt = model->add_option("--clearance", clearance, "m the jaws open beyond the contacts (default 0.01)")
                            ->check(CLI::Range(0.0, 1.0));
  auto* max_grasps_opt =
      model->add_option("--max-grasps", max_grasps, "keep the best N grasps (default 24)")->check(CLI::Range(1, 1000));
  model->add_flag("--no-grasps", model_cmd.no_grasps, "do not synthesize grasps");

  RecognizeCommand rec_cmd;
  auto* recognize = cli.add_subcommand("recognize", "Recognize objects in a depth image from disk (real-sensor path)");
  recognize->add_option("--depth", rec_cmd.depth, "16-bit depth PNG (BOP depth_scale) or ASCII PLY cloud (camera frame)");
  recognize->add_option("--camera", rec_cmd.camera, "camera JSON (fx, fy, cx, cy, width, height, depth_scale[, X_WC])");
  recognize->add_option("--bop", rec_cmd.bop, "BOP dataset folder: every image of --split (instead of --depth/--camera)");
  recognize->add_option("--split", rec_cmd.split, "BOP split folder (default test)");
  recognize->add_option("--bop-scene", rec_cmd.bop_scene, "only this BOP scene id");
  recognize->add_option("--model", rec_cmd.models, "model file(s) (YAML)")->required();
  recognize->add_option("--gt", rec_cmd.gt, "ground truth JSON to evaluate against");
  recognize->add_option("--scene", rec_cmd.scene, "scene YAML whose recognition parameters to use");
  recognize->add_option("--out", rec_cmd.out, "output folder (detections.json, overlay.png, hough.png)");

  MergeCommand merge_cmd;
  auto* merge = cli.add_subcommand("merge", "Merge the shards of a batch (trials --shard K/M) into the files one run writes");
  merge->add_option("shards", merge_cmd.shards, "the shards' --out folders, each shard once")->required();
  merge->add_option("--out", merge_cmd.out, "output folder (run.json, trials.jsonl, timings.jsonl, summary.json)")->required();

#ifdef BINPICK_WITH_SIM
  RenderCommand render_cmd;
  auto* render = cli.add_subcommand("render", "Drop and settle a scene, then write what the range finder sees");
  render->add_option("scene", render_cmd.scene, "scene YAML (default: the embedded default scene)");
  render->add_option("--out", render_cmd.out, "output folder");
  render->add_option("--bop", render_cmd.bop, "BOP dataset folder: the frame as scene 0, image 0, with models/ (--out and/or --bop)");
  render->add_option("--seed", render_cmd.seed, "master seed (default: the scene's)");

  RunCommand run_cmd;
  std::string run_condition;
  auto* run = cli.add_subcommand("run", "One bin-picking trial in closed loop (default: the embedded 20-casting scene)");
  run->add_option("scene", run_cmd.scene, "scene YAML (default: the embedded default scene)");
  run->add_option("--out", run_cmd.out, "output folder (picks.jsonl, summary.json, pictures)");
  run->add_option("--seed", run_cmd.seed, "master seed (default: the scene's)");
  run->add_option("--trial", run_cmd.trial, "trial index within the seed (default 0)");
  run->add_option("--condition", run_condition, "known | detected | detected+possible (default: the scene's)");
  std::string run_mode;
  run->add_option("--mode", run_mode, "physical | kinematic pick execution (default: the scene's execution.mode)");

  BatchCommand batch_cmd;
  std::string batch_condition, batch_mode;
  auto* trials = cli.add_subcommand("trials", "Seeded Monte-Carlo batch with Wilson intervals; resumable");
  auto* gate =
      cli.add_subcommand("gate", "Run a batch; exit 1 when the lower Wilson bound of pick success is below --min-success");
  for (auto* sub : {trials, gate}) {
    sub->add_option("scene", batch_cmd.scene, "scene YAML (default: the embedded default scene)");
    sub->add_option("--trials", batch_cmd.options.trials, "number of trials")->check(CLI::Range(1, 1000000));
    sub->add_option("--seed", batch_cmd.seed, "master seed (default: the scene's)");
    sub->add_option("--jobs", batch_cmd.options.jobs, "parallel jobs")->check(CLI::Range(1, 256));
    sub->add_option("--condition", batch_condition, "known | detected | detected+possible (default: the scene's)");
    sub->add_option("--mode", batch_mode, "physical | kinematic pick execution (default: the scene's execution.mode)");
    sub->add_option("--out", batch_cmd.options.out_dir, "output folder (run.json, trials.jsonl, timings.jsonl, summary.json)");
  }
  trials->add_flag("--resume", batch_cmd.options.resume, "continue an interrupted batch in --out (same settings)");
  trials->add_option("--bop", batch_cmd.options.bop_dir,
                     "BOP dataset folder (new or empty): each trial a scene, each frame an image, with models/");
  std::string shard_text;
  trials->add_option("--shard", shard_text,
                     "run shard K of M only: the trials i with i mod M = K-1 (merge the shards with binpick merge)");
  PaperCommand paper_cmd;
  auto* sim20 = cli.add_subcommand("paper-sim20", "The paper's 20-object simulation (§7) over seeds: its numbers beside ours");
  sim20->add_option("--scene", paper_cmd.scene, "scene (default scenes/paper-sim20.yaml)");
  sim20->add_option("--seeds", paper_cmd.seeds, "number of seeds")->check(CLI::Range(1, 1000000));
  sim20->add_option("--out", paper_cmd.out, "output folder");
  auto* conditions = cli.add_subcommand(
      "paper-conditions", "Figs. 7-9: known / detected / detected+possible on the same N trials, compared trial by trial");
  std::vector<std::string> condition_names;
  bool no_images = false;
  conditions->add_option("--scene", paper_cmd.scene, "scene (default: the embedded default scene)");
  conditions->add_option("--trials", paper_cmd.trials, "trials per condition")->check(CLI::Range(1, 1000000));
  conditions->add_option("--seed", paper_cmd.seed, "master seed of every condition's trials (default: the scene's)");
  conditions->add_option("--jobs", paper_cmd.jobs, "parallel jobs")->check(CLI::Range(1, 256));
  conditions->add_option("--conditions", condition_names, "conditions to run (default: known detected detected+possible)")
      ->delimiter(',');
  conditions->add_option("--set", paper_cmd.overrides, "scene key KEY=VALUE, e.g. recognition.low_threshold=3 (repeatable)");
  conditions->add_flag("--no-images", no_images, "skip the first-frame pictures of each condition");
  conditions->add_flag("--resume", paper_cmd.resume, "continue interrupted batches in --out");
  conditions->add_option("--out", paper_cmd.out, "output folder");
  std::string conditions_mode;
  conditions->add_option("--mode", conditions_mode, "physical | kinematic pick execution (default: the scene's execution.mode)");
  auto* experiment =
      cli.add_subcommand("paper-experiment", "The paper's §8 experiment: three castings, object 3 hidden; checks the result");
  experiment->add_option("--scene", paper_cmd.scene, "scene (default scenes/paper-experiment.yaml)");
  experiment->add_option("--out", paper_cmd.out, "output folder");
  gate->add_option("--min-success", batch_cmd.min_success, "threshold for the lower 95 % Wilson bound")
      ->required()
      ->check(CLI::Range(0.0, 1.0));
#endif

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return cli.exit(e);  // --help, --version
    // One line, like every other bad input.
    std::string what = e.what();
    for (auto& c : what)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "binpick: error: %s (see --help)\n", what.c_str());
    return 2;
  }
  spdlog::set_level(verbose ? spdlog::level::info : spdlog::level::warn);
  spdlog::set_pattern("binpick: %l: %v");
  auto dispatch = [&]() -> int {
    if (validate->parsed()) return validate_scene_files(scene_path);
    if (model->parsed()) {
      if (max_opening_opt->count() > 0) model_cmd.max_opening = max_opening;
      if (friction_opt->count() > 0) model_cmd.friction = friction;
      if (clearance_opt->count() > 0) model_cmd.clearance = clearance;
      if (max_grasps_opt->count() > 0) model_cmd.max_grasps = max_grasps;
      return run_model_command(model_cmd);
    }
    if (recognize->parsed()) {
      if (!rec_cmd.bop.empty()) return run_recognize_bop_command(rec_cmd);
      require_input(!rec_cmd.depth.empty() && !rec_cmd.camera.empty(), "recognize: expected --depth and --camera, or --bop");
      return run_recognize_command(rec_cmd);
    }
    if (merge->parsed()) return run_merge_command(merge_cmd);
#ifdef BINPICK_WITH_SIM
    if (render->parsed()) {
      require_input(!render_cmd.out.empty() || !render_cmd.bop.empty(), "render: expected --out DIR, --bop DIR or both");
      return run_render_command(render_cmd);
    }
    if (run->parsed()) {
      run_cmd.condition = parse_condition(run_condition);
      run_cmd.mode = parse_mode(run_mode);
      return run_run_command(run_cmd);
    }
    if (sim20->parsed()) return run_paper_sim20_command(paper_cmd);
    if (conditions->parsed()) {
      paper_cmd.mode = parse_mode(conditions_mode);
      for (const std::string& name : condition_names) {
        require_input(name == "known" || name == "detected" || name == "detected+possible",
                      "--conditions: expected a list of known, detected, detected+possible, got '" + name + "'");
        paper_cmd.conditions.push_back(*parse_condition(name));
      }
      paper_cmd.images = !no_images;
      return run_paper_conditions_command(paper_cmd);
    }
    if (experiment->parsed()) return run_paper_experiment_command(paper_cmd);
    if (trials->parsed() || gate->parsed()) {
      batch_cmd.options.condition = parse_condition(batch_condition);
      if (!shard_text.empty()) batch_cmd.options.shard = parse_shard(shard_text);
      batch_cmd.options.mode = parse_mode(batch_mode);
      batch_cmd.gate = gate->parsed();
      if (batch_cmd.options.out_dir == "binpick-trials" && batch_cmd.gate) batch_cmd.options.out_dir = "binpick-gate";
      return run_batch_command(batch_cmd);
    }
#endif
    return 0;
  };
  int code = 0;
  try {
    code = dispatch();
  } catch (const InputError& e) {
    std::fprintf(stderr, "binpick: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "binpick: runtime failure: %s\n", e.what());
    return 1;
  }
  // Tables and "wrote ..." lines are output too: a full disk behind a redirected stdout is a failure.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::clearerr(stdout);
    std::fprintf(stderr, "binpick: runtime failure: standard output: write failed\n");
    return code != 0 ? code : 1;
  }
  return code;
}

}  // namespace binpick::app
