// Recognition after feature extraction (voting, peaks, positions, possible objects) on synthetic
// scenes of 10, 20 and 50 L-blocks: time per stage and vote counts, exact and noisy features, and
// the effect of pose refinement on noisy features.
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"

#include "../../tests/recognition/test_recognize_fixtures.hpp"

#include <benchmark/benchmark.h>

#include <cstdio>

namespace binpick::recognition {
namespace {

using namespace testing;

struct Synthetic {
  SceneFeatures features;
  std::vector<GroundTruthObject> gt;
};

// Objects 0.15 m apart (denser than the diameter, so neighbours' patches are paired), seen on at
// least 3 faces; noise: normal tilt sigma (rad), centroid sigma (m), patches shrunk by up to 30 %.
Synthetic make_scene(const ObjectModel& model, int count, std::uint64_t seed, double tilt, double shift) {
  Synthetic s;
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d t(-0.3 + 0.15 * (i % 5), -0.3 + 0.15 * (i / 5), 0.75 + 0.1 * uniform01(rng));
    Pose X_CO;
    SceneFeatures one;
    do {
      X_CO = make_pose(random_rotation(rng), t);
      one = SceneFeatures{};
    } while (add_visible_planes(model, X_CO, one) < 3);
    for (auto& p : one.planes) {
      const Eigen::Vector3d axis(standard_normal(rng), standard_normal(rng), standard_normal(rng));
      const Eigen::Matrix3d tiltR = rot(axis, tilt * standard_normal(rng));
      const Eigen::Vector3d dc(shift * standard_normal(rng), shift * standard_normal(rng), shift * standard_normal(rng));
      p.normal_C = tiltR * p.normal_C;
      p.rect_axis_u_C = tiltR * p.rect_axis_u_C;
      p.rect_axis_v_C = tiltR * p.rect_axis_v_C;
      p.centroid_C += dc;
      p.rect_center_C += dc;
      p.offset = p.normal_C.dot(p.centroid_C);
      if (tilt > 0.0) {
        const double shrink = 0.7 + 0.3 * uniform01(rng);
        p.rect_half_u *= shrink;
        p.area *= shrink;
      }
    }
    s.features.planes.insert(s.features.planes.end(), one.planes.begin(), one.planes.end());
    s.gt.push_back({i, 0, X_CO, 1.0});
  }
  return s;
}

void report(const char* label, int objects, const RecognitionResult& r, const EvaluationResult& e) {
  const auto& st = r.stats;
  std::printf(
      "%-22s objects %2d planes %3d pairs %6lld far %6lld comparisons %8lld votes %6lld (%.1f%% of nC2, %.2f%% of comparisons) "
      "peaks %4d high %3d low %4d | detected %2d correct %2d false %2d possible %3d covered %d/%d | "
      "ms: voting %.2f peaks %.2f positions %.2f possible %.2f refine %.2f total %.2f | hough %zu B (dense %zu B)\n",
      label, objects, st.planes, st.scene_pairs, st.far_pairs, st.comparisons, st.votes, st.votes_pct_of_pairs,
      st.votes_pct_of_comparisons, st.peaks, st.high_peaks, st.low_peaks, st.detected, e.correct, e.false_detections, st.possible,
      e.undetected_covered, e.undetected, st.voting_ms, st.peaks_ms, st.positions_ms, st.possible_ms, st.refine_ms, st.total_ms,
      st.hough_bytes, st.hough_dense_bytes);
}

void BM_RecognizeFeatures(benchmark::State& state) {
  const int objects = static_cast<int>(state.range(0));
  const bool noisy = state.range(1) != 0;
  const std::vector<ObjectModel> models{make_l_block_model()};
  const Synthetic scene = make_scene(models[0], objects, 1000 + objects, noisy ? 0.01 : 0.0, noisy ? 0.001 : 0.0);
  RecognitionParams params;
  params.high_threshold = 3;  // an L-block seen on three faces gives three votes
  const Camera camera;
  RecognitionResult r;
  for (auto _ : state) {
    r = recognize_features(models, scene.features, camera, params);
    benchmark::DoNotOptimize(r.detected.data());
  }
  state.counters["votes"] = static_cast<double>(r.stats.votes);
  state.counters["planes"] = r.stats.planes;
  state.counters["detected"] = r.stats.detected;
  const EvaluationResult e = evaluate(models, r, scene.gt);
  state.counters["correct"] = e.correct;
  report(noisy ? "noisy(0.57deg,1mm)" : "exact", objects, r, e);
}
BENCHMARK(BM_RecognizeFeatures)->ArgsProduct({{10, 20, 50}, {0, 1}})->Unit(benchmark::kMillisecond);

// Effect of refinement and of the paper's threshold 5 on noisy features, over 10 seeds of 20 objects.
void BM_RefineEffect(benchmark::State& state) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  for (auto _ : state) {
    for (int threshold : {3, 5})
      for (bool refine : {false, true}) {
        int correct = 0, false_det = 0, total = 0;
        double mssd_sum = 0.0;
        int mssd_n = 0;
        for (int seed = 0; seed < 10; ++seed) {
          const Synthetic scene = make_scene(models[0], 20, 500 + seed, 0.02, 0.002);
          RecognitionParams params;
          params.high_threshold = threshold;
          params.refine = refine;
          const RecognitionResult r = recognize_features(models, scene.features, Camera{}, params);
          const EvaluationResult e = evaluate(models, r, scene.gt);
          correct += e.correct;
          false_det += e.false_detections;
          total += static_cast<int>(scene.gt.size());
          for (const auto& o : e.objects)
            if (o.correct) {
              mssd_sum += o.mssd;
              ++mssd_n;
            }
        }
        std::printf("noise 1.1deg/2mm threshold %d refine %d: correct %d/%d false %d mean MSSD of correct %.2f mm\n", threshold,
                    refine, correct, total, false_det, mssd_n ? 1000.0 * mssd_sum / mssd_n : 0.0);
      }
  }
}
BENCHMARK(BM_RefineEffect)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace binpick::recognition
