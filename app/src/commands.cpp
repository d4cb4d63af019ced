// Subcommands that need no simulator: validate, model, recognize (the real-sensor path), merge.
#include "binpick/app/commands.hpp"

#include "binpick/app/images.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/grasp_synthesis.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/model_recognizability.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/recognition/recognize.hpp"
#include "evaluation.hpp"
#include "json_util.hpp"

#include <spdlog/spdlog.h>

#include <cctype>
#include <cstdio>
#include <optional>

namespace binpick::app {

int validate_scene_files(const std::string& scene_path) {
  const Scene scene = load_scene(scene_path);
  const TrialContext context = load_context(scene);
  std::printf("%s: ok (%d objects of %zu models, %s layout, %s sensor, condition %s%s)\n", scene_path.c_str(),
              scene.object_count(), scene.objects.size(),
              scene.drop.layout == LayoutKind::kHeap       ? "heap"
              : scene.drop.layout == LayoutKind::kPaperSim ? "paper-sim"
                                                           : "explicit",
              scene.sensor.preset == SensorPreset::kIdeal          ? "ideal"
              : scene.sensor.preset == SensorPreset::kLightSection ? "light-section"
                                                                   : "kinect-like",
              to_string(scene.planning.condition), context.robot ? (", arm " + context.robot->name).c_str() : ", arm off");
  return 0;
}

namespace {

// `path` (relative to `from_dir`, or absolute) relative to `to_dir` when it can be, else absolute.
std::filesystem::path rebase(const std::filesystem::path& path, const std::filesystem::path& from_dir,
                             const std::filesystem::path& to_dir) {
  const std::filesystem::path full = path.is_absolute() ? path : from_dir / path;
  std::error_code ec;
  const std::filesystem::path rel = std::filesystem::relative(full, to_dir.empty() ? "." : to_dir, ec);
  return ec || rel.empty() ? std::filesystem::absolute(full) : rel;
}

bool is_model_file(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".yaml" || ext == ".yml";
}

}  // namespace

int run_model_command(const ModelCommand& command) {
  GripperModel gripper;
  GraspSynthesisParams synthesis;
  if (!command.gripper.empty()) {
    const GripperFile file = load_gripper_file(command.gripper);
    gripper = file.gripper;
    if (file.clearance) synthesis.clearance = *file.clearance;
  }
  if (command.max_opening) gripper.max_opening = *command.max_opening;
  // One pad, one coefficient: the friction cone of synthesis is the friction the pads grip with
  // in physical execution.
  if (command.friction) gripper.finger_friction = *command.friction;
  synthesis.friction = gripper.finger_friction;
  if (command.clearance) synthesis.clearance = *command.clearance;
  if (command.max_grasps) synthesis.max_grasps = *command.max_grasps;

  const std::filesystem::path input = command.mesh;
  ObjectModel model;
  ModelFileSpec spec;
  if (is_model_file(input)) {
    // A model file is extracted again with what it declares (scale, overrides, extraction keys).
    require_input(!command.scale, "--scale: " + input.string() + " is a model file, whose scale key sets the scale");
    spec = read_model_spec(input);
    if (!command.name.empty()) spec.name = command.name;
    model = build_model(spec, input.parent_path(), input.string());
    const std::filesystem::path out_dir = std::filesystem::path(command.out).parent_path();
    spec.mesh = rebase(spec.mesh, input.parent_path(), out_dir);
    for (auto& part : spec.convex_parts) part = rebase(part, input.parent_path(), out_dir);
  } else {
    const double scale = command.scale.value_or(1.0);
    // The file's path names the model in messages; the short name is what the model file records.
    model = extract_model(load_mesh(input, scale), input.string());
    model.name = command.name.empty() ? input.stem().string() : command.name;
    model.source = input;
    spec = spec_for_mesh(input, command.out, scale);
    spec.name = model.name;
  }
  std::optional<GraspSynthesis> synthesized;
  if (!command.no_grasps) {
    // A model file's hand-written grasps (those without a quality record) stay first; the
    // synthesized ones are made again for this gripper.
    std::vector<GraspPoint> grasps;
    for (const GraspPoint& g : model.grasps)
      if (!g.quality) grasps.push_back(g);
    synthesized = synthesize_grasps(model, gripper, synthesis);
    grasps.insert(grasps.end(), synthesized->grasps.begin(), synthesized->grasps.end());
    model.grasps = grasps;
  }
  std::fputs(describe_model(model).c_str(), stdout);
  if (synthesized) {
    std::fputs(describe_grasp_search(*synthesized, gripper, synthesis).c_str(), stdout);
    std::fputs(describe_grasps(model.grasps).c_str(), stdout);
    if (!synthesized->warning.empty()) spdlog::warn("{}", synthesized->warning);
  }
  if (!command.out.empty()) {
    spec.grasps = model.grasps;
    write_model_file(model, spec, command.out);
    std::printf("wrote %s (%zu grasps)\n", command.out.c_str(), model.grasps.size());
  }
  return 0;
}

int run_recognize_command(const RecognizeCommand& command) {
  const CameraFile camera = read_camera_json(command.camera);
  const std::filesystem::path depth_path = command.depth;
  std::string ext = depth_path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const DepthImage depth =
      ext == ".ply" ? read_ply_as_depth(depth_path, camera.camera) : read_depth_with_camera(depth_path, camera);
  std::vector<ObjectModel> models;
  for (const auto& m : command.models) {
    models.push_back(load_model(m));
    // A part the votes cannot pose is found by no vote: say so before the figures show it.
    for (const auto& w : recognizability(models.back()).warnings) spdlog::warn("{}", w);
  }
  const RecognitionParams params = command.scene.empty() ? RecognitionParams{} : load_scene(command.scene).recognition;
  const recognition::RecognitionResult result = recognition::recognize(models, depth, camera.camera, params);
  const auto& s = result.stats;
  std::printf("features %d planes + %d cylinders, %lld scene pairs, %lld votes (%.1f %% of pairs), %d high / %d low peaks\n",
              s.planes, s.cylinders, s.scene_pairs, s.votes, s.votes_pct_of_pairs, s.high_peaks, s.low_peaks);
  std::printf("detected %zu objects, %zu possible objects, %.1f ms\n", result.detected.size(), result.possible.size(),
              s.total_ms);
  for (std::size_t i = 0; i < result.detected.size(); ++i) {
    const auto& d = result.detected[i];
    std::printf("  detected %zu: model %s at %s, %d votes, support %d\n", i, models[d.model].name.c_str(),
                to_string(d.X_WO).c_str(), d.peak_votes, d.support);
  }
  Json out = detections_to_json(result);
  if (!command.gt.empty()) {
    out["evaluation"] = evaluate_against_file(models, result, command.gt);
    // Per model: with several models in one bin, pooled figures hide a model nobody finds.
    for (const auto& pm : out["evaluation"]["per_model"]) {
      const std::size_t m = pm["model"].get<std::size_t>();
      std::printf(
          "  evaluation, model %s: %d of %d visible objects found (recall %.2f), %d of %d detections correct (precision %.2f)\n",
          models[m].name.c_str(), pm["visible_correct"].get<int>(), pm["visible_objects"].get<int>(),
          pm["recall_visible"].get<double>(), pm["correct"].get<int>(), pm["detections"].get<int>(),
          pm["precision"].get<double>());
    }
  }
  if (!command.out.empty()) {
    const std::filesystem::path dir = command.out;
    std::filesystem::create_directories(dir);
    write_atomically(dir / "detections.json", [&](std::ostream& os) { os << out.dump(2) << '\n'; });
    const Environment env =
        planning::build_environment(models, result.detected, result.possible, Condition::kDetectedPossible, BinParams{});
    Environment objects_only;
    for (const auto& b : env.boxes)
      if (b.kind != BoxKind::kBin) objects_only.boxes.push_back(b);
    write_overlay_png(dir / "overlay.png", depth, camera.camera, objects_only, result, nullptr);
    write_hough_png(dir / "hough.png", result.hough);
    std::printf("wrote %s/{detections.json, overlay.png, hough.png}\n", dir.string().c_str());
  }
  return 0;
}

int report_failed_trials(const Json& summary) {
  const long long failed = summary["failed_trials"].get<long long>();
  if (failed == 0) return 0;
  std::fflush(stdout);
  std::fprintf(stderr, "binpick: %lld of %lld trials failed with a runtime error (their records in trials.jsonl say why)\n",
               failed, summary["trials"].get<long long>());
  return 1;
}

int run_merge_command(const MergeCommand& command) {
  std::vector<std::filesystem::path> dirs(command.shards.begin(), command.shards.end());
  const BatchResult result = merge_shards(dirs, command.out);
  Json shown = result.summary;
  shown.update(result.timing_summary);
  std::fputs(format_summary(shown).c_str(), stdout);
  std::printf("merged %zu shards; wrote %s/{run.json, trials.jsonl, timings.jsonl, summary.json, timing_summary.json}\n",
              dirs.size(), command.out.c_str());
  return report_failed_trials(result.summary);
}

}  // namespace binpick::app
