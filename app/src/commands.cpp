// Subcommands that need no simulator: validate, model, recognize (the real-sensor path), merge.
#include "binpick/app/commands.hpp"

#include "binpick/app/bop.hpp"
#include "binpick/app/images.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/grasp_synthesis.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/model_recognizability.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "evaluation.hpp"
#include "json_util.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <map>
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

namespace {

/// n numbers of a BOP JSON array, or an InputError naming the file and key.
std::vector<double> bop_numbers(const Json& j, const char* key, std::size_t n, const std::string& where) {
  require_input(j.contains(key) && j[key].is_array() && j[key].size() == n, where + ": expected " + key + " with " +
                                                                                  std::to_string(n) + " numbers");
  std::vector<double> v;
  for (const auto& x : j[key]) {
    require_input(x.is_number(), where + ": " + key + ": expected numbers");
    v.push_back(x.get<double>());
  }
  return v;
}

Pose bop_pose(const Json& j, const char* R_key, const char* t_key, const std::string& where) {
  const auto R = bop_numbers(j, R_key, 9, where), t = bop_numbers(j, t_key, 3, where);
  Pose X = Pose::Identity();
  for (int k = 0; k < 9; ++k) X.linear()(k / 3, k % 3) = R[static_cast<std::size_t>(k)];
  X.translation() = Eigen::Vector3d(t[0], t[1], t[2]) / 1000.0;
  return X;
}

/// The keys of a BOP per-image JSON object, as image ids in numeric order.
std::vector<int> image_ids(const Json& j, const std::string& where) {
  require_input(j.is_object(), where + ": expected an object keyed by image id");
  std::vector<int> ids;
  for (const auto& [key, value] : j.items()) {
    require_input(!key.empty() && std::all_of(key.begin(), key.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }),
                  where + ": expected image ids as keys, got '" + key + "'");
    ids.push_back(std::stoi(key));
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace

int run_recognize_bop_command(const RecognizeCommand& command) {
  const std::filesystem::path split = std::filesystem::path(command.bop) / command.split;
  require_input(std::filesystem::is_directory(split), split.string() + ": no such BOP split folder");
  require_input(!command.models.empty(), "recognize --bop: expected --model M.yaml (model k poses obj_id k + 1)");
  std::vector<ObjectModel> models;
  // A model named obj_NNNNNN (binpick model's default name for BOP's obj_NNNNNN.ply) poses obj_id
  // NNNNNN; any other the obj_id of its position (1, 2, ...), as the export numbers them.
  std::vector<int> obj_ids;
  std::map<int, int> model_of_obj;
  for (const auto& m : command.models) {
    models.push_back(load_model(m));
    const std::string& name = models.back().name;
    int id = static_cast<int>(models.size());
    if (name.size() == 10 && name.rfind("obj_", 0) == 0 &&
        std::all_of(name.begin() + 4, name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
      id = std::stoi(name.substr(4));
    require_input(model_of_obj.emplace(id, static_cast<int>(models.size()) - 1).second,
                  m + ": a second model for obj_id " + std::to_string(id));
    obj_ids.push_back(id);
  }
  const RecognitionParams params = command.scene.empty() ? RecognitionParams{} : load_scene(command.scene).recognition;
  std::vector<std::pair<int, std::filesystem::path>> scenes;
  for (const auto& e : std::filesystem::directory_iterator(split)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory() || name.empty() || !std::all_of(name.begin(), name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
      continue;
    const int id = std::stoi(name);
    if (!command.bop_scene || *command.bop_scene == id) scenes.emplace_back(id, e.path());
  }
  std::sort(scenes.begin(), scenes.end());
  require_input(!scenes.empty(), split.string() + ": no scene folder" +
                                     (command.bop_scene ? " " + std::to_string(*command.bop_scene) : std::string()));
  std::string csv = std::string(bop::kResultsHeader) + "\n";
  long long images = 0, detections = 0, gt_objects = 0, visible = 0, visible_correct = 0, correct = 0;
  bool with_gt = false;
  for (const auto& [scene_id, dir] : scenes) {
    const std::string cam_path = (dir / "scene_camera.json").string();
    const Json cams = Json::parse(read_text_file(cam_path), nullptr, false);
    require_input(!cams.is_discarded(), cam_path + ": not valid JSON");
    Json gts, infos;
    if (std::filesystem::exists(dir / "scene_gt.json")) {
      gts = Json::parse(read_text_file(dir / "scene_gt.json"), nullptr, false);
      require_input(gts.is_object(), (dir / "scene_gt.json").string() + ": expected an object keyed by image id");
      if (std::filesystem::exists(dir / "scene_gt_info.json")) infos = Json::parse(read_text_file(dir / "scene_gt_info.json"), nullptr, false);
      with_gt = true;
    }
    for (const int im : image_ids(cams, cam_path)) {
      const std::string key = std::to_string(im), where = cam_path + ": image " + key;
      const Json& c = cams[key];
      const auto K = bop_numbers(c, "cam_K", 9, where);
      require_input(c.contains("depth_scale") && c["depth_scale"].is_number(), where + ": expected depth_scale");
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", im);
      const DepthImage depth = read_depth_png(dir / "depth" / name, c["depth_scale"].get<double>());
      Camera camera;
      camera.intrinsics = CameraIntrinsics{depth.width, depth.height, K[0], K[4], K[2], K[5]};
      camera.intrinsics.validate(where + ": cam_K");
      if (c.contains("cam_R_w2c")) camera.X_WC = bop_pose(c, "cam_R_w2c", "cam_t_w2c", where).inverse();
      const recognition::RecognitionResult result = recognition::recognize(models, depth, camera, params);
      const Pose X_CW = camera.X_WC.inverse();
      for (const auto& d : result.detected)
        csv += bop::result_line(scene_id, im, obj_ids[static_cast<std::size_t>(d.model)], d.score, X_CW * d.X_WO, result.stats.total_ms / 1000.0) + "\n";
      ++images;
      detections += static_cast<long long>(result.detected.size());
      if (gts.is_object() && gts.contains(key)) {
        std::vector<recognition::GroundTruthObject> truth;
        for (std::size_t g = 0; g < gts[key].size(); ++g) {
          const Json& o = gts[key][g];
          const auto model = model_of_obj.find(o.value("obj_id", 0));
          if (model == model_of_obj.end()) continue;  // an object no model poses
          double visib = 1.0;
          if (infos.is_object() && infos.contains(key) && g < infos[key].size()) visib = infos[key][g].value("visib_fract", 1.0);
          truth.push_back({static_cast<int>(g), model->second, camera.X_WC * bop_pose(o, "cam_R_m2c", "cam_t_m2c", where + " gt"), visib});
        }
        const auto e = recognition::evaluate(models, result, truth);
        gt_objects += static_cast<long long>(truth.size());
        visible += e.visible_objects;
        visible_correct += e.visible_correct;
        correct += e.correct;
      }
    }
  }
  std::printf("%lld images of %zu scenes: %lld detections\n", images, scenes.size(), detections);
  if (with_gt)
    std::printf("evaluation: %lld of %lld visible objects found (recall %.2f), %lld of %lld detections correct (precision %.2f), %lld ground-truth objects\n",
                visible_correct, visible, visible > 0 ? static_cast<double>(visible_correct) / static_cast<double>(visible) : 0.0, correct,
                detections, detections > 0 ? static_cast<double>(correct) / static_cast<double>(detections) : 1.0, gt_objects);
  if (!command.out.empty()) {
    std::filesystem::create_directories(command.out);
    const std::filesystem::path path = std::filesystem::path(command.out) / "binpick_results.csv";
    write_atomically(path, [&](std::ostream& os) { os << csv; });
    std::printf("wrote %s\n", path.string().c_str());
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
