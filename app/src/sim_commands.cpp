// Subcommands that drive the simulator: render, run, trials, gate.
#include "binpick/app/batch.hpp"
#include "binpick/app/bop.hpp"
#include "binpick/app/commands.hpp"
#include "binpick/app/default_scene.hpp"  // generated from scenes/default.yaml
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"
#include "json_util.hpp"
#include "sim_sensor_view.hpp"

#include <csignal>
#include <cstdio>
#include <fstream>

namespace binpick::app {

int run_render_command(const RenderCommand& command) {
  const Scene scene = load_scene_or_default(command.scene);
  const TrialContext context = load_context(scene);
  const std::uint64_t seed = command.seed.value_or(scene.seed);
  Rng drop_rng = make_rng(seed, 0, "drop"), sensor_rng = make_rng(seed, 0, "sensor");
  sim::World world(scene, context.physics);
  const sim::SettleReport settled = world.populate(drop_rng);
  const SensorView sensor(scene, context.models);
  const Camera& camera = sensor.camera();
  const WorldSnapshot view = sensor.snapshot(world);
  const Frame frame = sensor.render(view);
  const DepthImage depth = sensor.sense(frame, view, sensor_rng);
  const auto truth = sensor.ground_truth(frame, view);

  if (!command.bop.empty()) {
    bop::write_dataset_files(command.bop, camera.intrinsics, context.models);
    bop::SceneWriter writer(bop::scene_dir(command.bop, 0), 0);
    Json ids = Json::array();
    for (const auto& g : truth) ids.push_back(g.id);
    writer.add_image(0, camera, depth, sensor.bop_objects(frame, view), {}, Json{{"objects", ids}});
    writer.commit(Json{{"format", "binpick pick sequence"}, {"scene", scene.name}, {"seed", seed}, {"trial", 0}});
    std::printf("wrote BOP dataset %s: camera.json, models/ (%zu models), test/000000 (1 image, %zu objects)\n",
                command.bop.c_str(), context.models.size(), truth.size());
  }
  if (command.out.empty()) return 0;
  const std::filesystem::path dir = command.out;
  std::filesystem::create_directories(dir);
  const double depth_scale = 0.1;  // mm per unit: 0.1 mm steps up to 6.5 m
  write_depth_png(depth, dir / "depth.png", depth_scale);
  write_camera_json(camera, depth_scale, dir / "camera.json");
  write_label_png(frame.label, dir / "label.png");
  write_ply(depth, camera, dir / "cloud.ply");
  write_depth_colormap_png(depth, dir / "depth_color.png");
  write_depth_colormap_png(frame.depth, dir / "depth_ideal_color.png");
  Json gt = Json::array();
  for (const auto& g : truth) {
    Json j = pose_to_json(g.X_WO);
    j["id"] = g.id;
    j["model"] = g.model;
    j["visible_fraction"] = g.visible_fraction;
    gt.push_back(j);
  }
  Json support = Json::array();
  for (const auto& [upper, lower] : world.support_graph()) support.push_back({upper, lower});
  const Json gt_file{{"objects", gt},
                     {"support", support},
                     {"settled", settled.settled},
                     {"settle_time", settled.settle_time},
                     {"left_bin", settled.left_bin}};
  write_atomically(dir / "scene_gt.json", [&](std::ostream& os) { os << gt_file.dump(2) << '\n'; });
  std::printf("%zu objects settled in %.2f s (simulated)%s; %zu of %d pixels have a return\n", truth.size(), settled.settle_time,
              settled.settled ? "" : " (not fully settled)", depth.valid_count(), depth.width * depth.height);
  std::printf("wrote %s/{depth.png, camera.json, label.png, cloud.ply, depth_color.png, depth_ideal_color.png, scene_gt.json}\n",
              dir.string().c_str());
  return 0;
}

int run_run_command(const RunCommand& command) {
  const Scene scene = load_scene_or_default(command.scene);
  const TrialContext context = load_context(scene);
  const std::uint64_t seed = command.seed.value_or(scene.seed);
  const std::filesystem::path dir = command.out;
  std::filesystem::create_directories(dir);
  LineAppender picks(dir / "picks.jsonl", /*truncate=*/true);
  TrialOptions options;
  options.condition = command.condition;
  options.mode = command.mode;
  options.image_dir = dir;
  std::printf("binpick run: scene '%s', seed %llu, trial %llu, %s execution\n", scene.name.c_str(),
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(command.trial),
              to_string(command.mode.value_or(scene.execution.mode)));
  std::printf("  frame in bin  planes  votes  detected  possible  rejected  outcome\n");
  options.on_pick = [&](const Json& pick) {
    picks.append(pick.dump(-1, ' ', false, Json::error_handler_t::replace));
    const auto& r = pick["recognition"];
    std::string outcome = pick["outcome"].get<std::string>();
    if (pick.contains("hit")) outcome += " (" + pick["hit"].get<std::string>() + " " + pick["hit_part"].get<std::string>() + ")";
    if (pick.contains("shaken")) outcome += ", bin shaken";
    if (pick.contains("target_actual") && pick["outcome"] != "collision" && pick["target_actual"].get<int>() >= 0)
      outcome += " object " + std::to_string(pick["target_actual"].get<int>());
    if (pick.contains("carried_hit")) {
      outcome +=
          " (struck " +
          (pick["carried_hit"] == "bin" ? std::string("the bin") : "object " + std::to_string(pick["hit_object"].get<int>())) +
          ")";
    }
    if (pick.contains("slip_phase")) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), " (%s, %.3f m up)", pick["slip_phase"].get<std::string>().c_str(),
                    pick["slip_height"].get<double>());
      outcome += buf;
    }
    if (pick.contains("entangled")) {
      outcome += " (with";
      for (const auto& id : pick["entangled"]) outcome += " " + std::to_string(id.get<int>());
      outcome += ")";
    }
    if (pick.contains("disturbed") && !pick["disturbed"].empty())
      outcome += ", " + std::to_string(pick["disturbed"].size()) + " disturbed";
    std::printf("  %4d  %6d  %6d  %5lld  %8d  %8d  %8zu  %s\n", pick["attempt"].get<int>() + 1, pick["in_bin"].get<int>(),
                r["planes"].get<int>(), r["votes"].get<long long>(), r["detected"].get<int>(), r["possible"].get<int>(),
                pick["rejected"].size(), outcome.c_str());
    std::fflush(stdout);
  };
  const TrialOutput out = run_trial(context, seed, command.trial, options);
  picks.close();
  Json summary = summarize({out.record}, {out.timings});
  summary["trial"] = out.record;
  summary["trial"].erase("picks");
  write_atomically(dir / "summary.json", [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  write_atomically(dir / "timings.json", [&](std::ostream& os) { os << out.timings.dump(2) << '\n'; });
  std::printf("\n%d of %d objects picked in %d attempts; trial ended: %s\n", out.record["successes"].get<int>(),
              out.record["objects"].get<int>(), out.record["attempts"].get<int>(), out.record["stop"].get<std::string>().c_str());
  std::fputs(format_summary(summary).c_str(), stdout);
  std::printf(
      "wrote %s/{picks.jsonl, summary.json, timings.json, depth.png, camera.json, depth_color.png, overlay.png, hough.png}\n",
      dir.string().c_str());
  return 0;
}

int run_batch_command(const BatchCommand& command) {
  const Scene scene = load_scene_or_default(command.scene);
  const TrialContext context = load_context(scene);
  BatchOptions options = command.options;
  options.seed = command.seed.value_or(scene.seed);
  if (command.scene.empty()) options.scene_yaml = kDefaultSceneYaml;
  options.stop_on_signal = true;
  const BatchResult result = run_batch(context, options);
  const Json& summary = result.summary;
  Json shown = summary;
  shown.update(result.timing_summary);
  std::fputs(format_summary(shown).c_str(), stdout);
  std::printf("wrote %s/{run.json, trials.jsonl, timings.jsonl, summary.json, timing_summary.json}\n",
              options.out_dir.string().c_str());
  if (result.stopped_by_signal != 0) {
    std::fflush(stdout);
    std::fprintf(stderr, "binpick: stopped by %s after %lld complete trials; continue with --resume\n",
                 result.stopped_by_signal == SIGINT ? "SIGINT" : "SIGTERM", summary["trials"].get<long long>());
    return 128 + result.stopped_by_signal;  // the shell's convention: 130 for SIGINT, 143 for SIGTERM
  }
  const int failed = report_failed_trials(summary);
  if (!command.gate) return failed;
  const double low = summary["pick_success"]["low"].get<double>();
  const double rate = summary["pick_success"]["rate"].get<double>();
  const bool pass = low >= command.min_success;
  std::printf("gate: pick success %.1f %%, lower 95 %% Wilson bound %.1f %% %s threshold %.1f %%: %s\n", 100 * rate, 100 * low,
              pass ? ">=" : "<", 100 * command.min_success, pass ? "PASS" : "FAIL");
  return pass ? failed : 1;
}

}  // namespace binpick::app
