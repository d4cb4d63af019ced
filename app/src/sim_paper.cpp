// The paper's §7 simulation regenerated with statistics over seeds instead of one example. Tables
// go to stdout and to DIR/*.md for docs/RESULTS.md.
#include "binpick/app/batch.hpp"
#include "binpick/app/commands.hpp"
#include "binpick/app/images.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/planner.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"
#include "evaluation.hpp"
#include "json_util.hpp"
#include "sim_sensor_view.hpp"
#include "binpick/core/source_paths.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <sstream>

namespace binpick::app {
namespace {

struct Spread {
  double median = 0, lo = 0, hi = 0, mean = 0;
};

Spread spread(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  s.median = median(v);
  s.lo = *std::min_element(v.begin(), v.end());
  s.hi = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  return s;
}

std::string row(const char* name, const char* paper, const Spread& s, const char* fmt) {
  char a[64], b[64], c[64], line[256];
  // The median of an even number of counts can fall halfway: "%.0f" would print 19.5 as 20.
  const bool half = std::string(fmt) == "%.0f" && s.median != std::floor(s.median);
  std::snprintf(a, sizeof(a), half ? "%.1f" : fmt, s.median);
  std::snprintf(b, sizeof(b), fmt, s.lo);
  std::snprintf(c, sizeof(c), fmt, s.hi);
  std::snprintf(line, sizeof(line), "| %s | %s | %s | %s – %s |\n", name, paper, a, b, c);
  return line;
}

}  // namespace

int run_paper_sim20_command(const PaperCommand& command) {
  const Scene scene =
      load_scene_or_default(command.scene.empty() ? std::string(BINPICK_SOURCE_DIR) + "/scenes/paper-sim20.yaml" : command.scene);
  const TrialContext context = load_context(scene);
  const std::filesystem::path dir = command.out;
  std::filesystem::create_directories(dir);
  const SensorView sensor(scene, context.models);
  const Camera& camera = sensor.camera();

  std::vector<double> planes, features, votes, pct, correct, false_det, low_peaks, possible, covered, undetected, ms, recall;
  Json per_seed = Json::array();
  recognition::RecognitionWorkspace workspace;
  for (int k = 0; k < command.seeds; ++k) {
    const std::uint64_t seed = scene.seed + static_cast<std::uint64_t>(k);
    Rng drop_rng = make_rng(seed, 0, "drop"), sensor_rng = make_rng(seed, 0, "sensor");
    sim::World world(scene, context.physics);
    (void)world.populate(drop_rng);
    const WorldSnapshot view = sensor.snapshot(world);
    const Frame frame = sensor.render(view);
    const DepthImage depth = sensor.sense(frame, view, sensor_rng);
    const auto t0 = std::chrono::steady_clock::now();
    const auto rec = recognition::recognize(context.recognition_models, depth, camera, scene.recognition, workspace);
    const double elapsed = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto e = recognition::evaluate(context.models, rec, sensor.ground_truth(frame, view));
    const auto& s = rec.stats;
    planes.push_back(s.planes);
    features.push_back(s.planes + s.cylinders);
    votes.push_back(static_cast<double>(s.votes));
    pct.push_back(s.votes_pct_of_pairs);
    correct.push_back(e.correct);
    false_det.push_back(e.false_detections);
    low_peaks.push_back(s.low_peaks);
    possible.push_back(s.possible);
    undetected.push_back(e.undetected);
    covered.push_back(e.undetected_covered);
    recall.push_back(e.recall_visible);
    ms.push_back(elapsed);
    per_seed.push_back(Json{{"seed", seed},
                            {"objects", view.instances.size()},
                            {"stats", recognition_stats_to_json(s)},
                            {"evaluation", evaluation_to_json_brief(e)}});
    if (k == 0) {
      write_hough_png(dir / "sim20_hough.png", rec.hough);
      const Environment env =
          planning::build_environment(context.models, rec.detected, rec.possible, Condition::kDetectedPossible, scene.bin);
      write_overlay_png(dir / "sim20_overlay.png", depth, camera, env, rec, nullptr);
      write_depth_colormap_png(depth, dir / "sim20_depth.png");
    }
    std::fprintf(stderr, "seed %llu: %d planes, %lld votes, %d correct, %d false, %d low peaks\n",
                 static_cast<unsigned long long>(seed), s.planes, s.votes, e.correct, e.false_detections, s.low_peaks);
  }
  std::ostringstream md;
  md << "20 blocks lying apart on the floor (self-occlusion only), " << scene.camera.intrinsics.width << "×"
     << scene.camera.intrinsics.height << " light-section range image, peak threshold " << scene.recognition.high_threshold
     << ", " << command.seeds << " seeds.\n\n";
  md << "| measure | paper (§7) | ours, median | ours, min – max |\n|---|---|---|---|\n";
  md << row("planes seen", "97", spread(planes), "%.0f");
  md << row("features seen (planes + cylinders)", "97", spread(features), "%.0f");
  md << row("votes", "608", spread(votes), "%.0f");
  md << row("votes as % of nC2", "13 %", spread(pct), "%.1f %%");
  md << row("objects detected correctly (of 20)", "12", spread(correct), "%.0f");
  md << row("false detections", "—", spread(false_det), "%.0f");
  {
    double total = 0;
    for (const double f : false_det) total += f;
    md << "| false detections, all seeds together | — | " << total << " | |\n";
  }
  md << row("recall over objects ≥ 50 % visible", "—", spread(recall), "%.2f");
  md << row("low peaks", "3 objects as low peaks", spread(low_peaks), "%.0f");
  md << row("possible objects", "—", spread(possible), "%.0f");
  md << row("undetected objects", "8", spread(undetected), "%.0f");
  md << row("undetected objects covered by a possible object", "3", spread(covered), "%.0f");
  md << row("time, features to poses (ms)", "~2000 (200 MHz SGI Indy)", spread(ms), "%.1f");
  write_atomically(dir / "sim20.md", [&](std::ostream& os) { os << md.str(); });
  write_atomically(dir / "sim20.json", [&](std::ostream& os) { os << per_seed.dump(2) << '\n'; });
  std::fputs(md.str().c_str(), stdout);
  std::printf("wrote %s/{sim20.md, sim20.json, sim20_hough.png, sim20_overlay.png, sim20_depth.png}\n", dir.string().c_str());
  return 0;
}

}  // namespace binpick::app
