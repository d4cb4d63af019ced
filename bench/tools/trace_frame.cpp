// Developers' tool: where recognition loses an object. Runs recognize() on one rendered frame with
// every stage's hypotheses traced and, per ground-truth object (read here, for this report only),
// prints the closest hypothesis after each stage (MSSD relative to the diameter) and its depth
// support. Usage: binpick_trace_frame FRAME_DIR MODEL.yaml [SCENE.yaml]
//   FRAME_DIR holds `binpick render` output (depth.png, camera.json, scene_gt.json).
#include "binpick/core/depth_image.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "../../recognition/src/stages.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <map>

using namespace binpick;
using namespace binpick::recognition;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FRAME_DIR MODEL.yaml [SCENE.yaml]\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path dir = argv[1];
    const ObjectModel model = load_model(argv[2]);
    const RecognitionParams params = argc > 3 ? load_scene(argv[3]).recognition : RecognitionParams{};
    const CameraFile cam = read_camera_json(dir / "camera.json");
    const DepthImage depth = read_depth_with_camera(dir / "depth.png", cam);
    const std::vector<RecognitionModel> models{compile(model, params)};
    RecognitionWorkspace ws;
    std::vector<detail::StageTrace> trace;
    const RecognitionResult r = detail::recognize_traced(models, depth, cam.camera, params, ws, trace);
    // The fine samples the scorer reads at a pose (those the part does not hide, with self-occlusion).
    const detail::CompiledModel& c = models[0].compiled();
    auto support = [&](const Pose& X_CO) {
      const SurfaceSamples& samples =
          c.fine_views.empty() ? c.fine
                               : c.fine_views.seen_from(c.fine_views.nearest(ViewSamples::view_direction(X_CO, c.view_centre_O)));
      return depth_support(samples, X_CO, depth, cam.camera.intrinsics, params.verification.inlier_tolerance,
                           params.verification.see_through_margin);
    };
    nlohmann::json gt;
    std::ifstream(dir / "scene_gt.json") >> gt;
    const Pose X_CW = cam.camera.X_WC.inverse();
    std::printf("features %d planes %d cylinders; %zu detected\n", r.stats.planes, r.stats.cylinders, r.detected.size());
    for (const auto& t : trace) std::printf("  stage %-14s %zu hypotheses\n", t.stage, t.hypotheses.size());
    for (const auto& o : gt["objects"]) {
      Pose X_WO = Pose::Identity();
      for (int i = 0; i < 16; ++i) X_WO.matrix()(i / 4, i % 4) = o["X"][i].get<double>();
      const double vis = o["visible_fraction"].get<double>();
      if (vis < 0.5) continue;
      const Pose X_CO = X_CW * X_WO;
      std::printf("object %d (visible %.2f):", o["id"].get<int>(), vis);
      std::map<std::string, std::pair<double, detail::Hypothesis>> best;
      for (const auto& t : trace)
        for (const auto& h : t.hypotheses) {
          const double e = mssd(model, h.X_CO, X_CO) / model.diameter;
          auto it = best.find(t.stage);
          if (it == best.end() || e < it->second.first) best[t.stage] = {e, h};
        }
      for (const auto& t : trace) {
        const auto it = best.find(t.stage);
        if (it == best.end()) continue;
        const auto& h = it->second.second;
        const DepthSupport s = support(h.X_CO);
        std::printf(" | %s %.3f%s%s f%d m%d i%d t%d", t.stage, it->second.first, h.low ? " low" : "",
                    h.face_plane >= 0 ? " face" : "", s.facing, s.measured, s.inliers, s.through);
      }
      // The true pose's own support, for comparison.
      const DepthSupport s = support(X_CO);
      std::printf(" | TRUE f%d m%d i%d t%d\n", s.facing, s.measured, s.inliers, s.through);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
