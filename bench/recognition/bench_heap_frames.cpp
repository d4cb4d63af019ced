// Speed of extract_features() on rendered heap frames (physics-dropped castings, real sensor
// presets), which the synthetic scenes of bench_features.cpp only approximate. The frames come from
// a folder of `binpick render` outputs (<dir>/<name>/{depth.png,camera.json}, e.g. the cache of
// heap_recall.py) named by BINPICK_BENCH_FRAMES; without it the benchmark is skipped.
// BM_RecognizeHeapFrames runs the whole recognize() with the casting model and scenes/default.yaml's
// recognition parameters and prints the per-stage medians.
#include "binpick/core/depth_image.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/core/source_paths.hpp"
#include "binpick/recognition/features.hpp"
#include "binpick/recognition/recognize.hpp"
#include "heap_frames.hpp"
#include "../../recognition/src/simd_level.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using Frame = binpick::bench::HeapFrame;
const std::vector<Frame>& frames() { return binpick::bench::heap_frames(); }

bool skipped_without_frames(benchmark::State& state, const std::vector<Frame>& all) {
  if (!all.empty()) return false;
  state.SkipWithError("set BINPICK_BENCH_FRAMES to a folder of rendered frames (heap_recall.py --cache <dir>/<preset>)");
  return true;
}

// The casting model and scenes/default.yaml's recognition parameters, as the closed loop runs them.
struct ClosedLoopSetup {
  std::vector<binpick::ObjectModel> models;
  binpick::RecognitionParams params;
};
ClosedLoopSetup closed_loop_setup() {
  const std::filesystem::path root = BINPICK_SOURCE_DIR;
  return {{binpick::load_model(root / "models/casting/casting.yaml")},
          binpick::load_scene(root / "scenes/default.yaml").recognition};
}

// Per-frame medians: a frame's mean over the runs, then the median over frames.
double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void BM_ExtractFeaturesHeapFrames(benchmark::State& state) {
  const std::vector<Frame>& all = frames();
  if (skipped_without_frames(state, all)) return;
  const binpick::RecognitionParams params;
  std::vector<double> normals(all.size()), regions(all.size());
  double planes = 0.0, cylinders = 0.0;
  std::size_t runs = 0;
  for (auto _ : state) {
    planes = cylinders = 0.0;
    for (std::size_t k = 0; k < all.size(); ++k) {
      const auto f = binpick::recognition::extract_features(all[k].depth, all[k].intrinsics, params);
      benchmark::DoNotOptimize(f.planes.data());
      normals[k] += f.normals_ms;
      regions[k] += f.regions_ms;
      planes += static_cast<double>(f.planes.size());
      cylinders += static_cast<double>(f.cylinders.size());
    }
    ++runs;
  }
  std::vector<double> total(all.size());
  for (std::size_t k = 0; k < all.size(); ++k) {
    normals[k] /= static_cast<double>(runs);
    regions[k] /= static_cast<double>(runs);
    total[k] = normals[k] + regions[k];
  }
  const double n = static_cast<double>(all.size());
  state.counters["frames"] = n;
  state.counters["normals_ms_med"] = median_of(normals);
  state.counters["regions_ms_med"] = median_of(regions);
  state.counters["total_ms_med"] = median_of(total);
  state.counters["total_ms_max"] = *std::max_element(total.begin(), total.end());
  state.counters["planes_per_frame"] = planes / n;
  state.counters["cylinders_per_frame"] = cylinders / n;
}

void BM_RecognizeHeapFrames(benchmark::State& state) {
  const std::vector<Frame>& all = frames();
  if (skipped_without_frames(state, all)) return;
  const ClosedLoopSetup setup = closed_loop_setup();
  const std::vector<binpick::ObjectModel>& models = setup.models;
  const binpick::RecognitionParams& params = setup.params;
  // Per frame, summed over the runs: features, positions (incl. possible), refine (incl. verify), total.
  const std::size_t n = all.size();
  std::vector<double> features(n), positions(n), refine(n), total(n);
  double detected = 0.0;
  std::size_t runs = 0;
  // As the closed loop runs: the models compiled once, one workspace for every frame.
  const std::vector<binpick::recognition::RecognitionModel> compiled = binpick::recognition::compile(models, params);
  binpick::recognition::RecognitionWorkspace workspace;
  for (auto _ : state) {
    detected = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto r = binpick::recognition::recognize(compiled, all[k].depth, all[k].camera, params, workspace);
      benchmark::DoNotOptimize(r.detected.data());
      features[k] += r.stats.features_ms;
      positions[k] += r.stats.positions_ms + r.stats.possible_ms;
      refine[k] += r.stats.refine_ms;
      total[k] += r.stats.total_ms;
      detected += static_cast<double>(r.detected.size());
    }
    ++runs;
  }
  for (auto* v : {&features, &positions, &refine, &total})
    for (double& x : *v) x /= static_cast<double>(runs);
  state.counters["frames"] = static_cast<double>(n);
  state.counters["features_ms_med"] = median_of(features);
  state.counters["positions_ms_med"] = median_of(positions);
  state.counters["refine_verify_ms_med"] = median_of(refine);
  state.counters["total_ms_med"] = median_of(total);
  state.counters["detected_per_frame"] = detected / static_cast<double>(n);
  state.counters["simd_level"] = static_cast<double>(binpick::recognition::detail::simd_level());  // 0 sse2, 1 avx2, 2 avx512
}

// The stages after feature extraction alone (votes to verification), on features extracted once per
// frame: their medians without the features' time and noise, and a focused profile target.
void BM_RecognizeAfterFeaturesHeapFrames(benchmark::State& state) {
  const std::vector<Frame>& all = frames();
  if (skipped_without_frames(state, all)) return;
  const ClosedLoopSetup setup = closed_loop_setup();
  const std::vector<binpick::ObjectModel>& models = setup.models;
  const binpick::RecognitionParams& params = setup.params;
  const std::size_t n = all.size();
  std::vector<binpick::recognition::SceneFeatures> scene(n);
  for (std::size_t k = 0; k < n; ++k) scene[k] = binpick::recognition::extract_features(all[k].depth, all[k].intrinsics, params);
  std::vector<double> positions(n), refine(n), total(n);
  double detected = 0.0;
  std::size_t runs = 0;
  const std::vector<binpick::recognition::RecognitionModel> compiled = binpick::recognition::compile(models, params);
  binpick::recognition::RecognitionWorkspace workspace;
  for (auto _ : state) {
    detected = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto r =
          binpick::recognition::recognize_features(compiled, scene[k], all[k].camera, params, workspace, &all[k].depth);
      benchmark::DoNotOptimize(r.detected.data());
      positions[k] += r.stats.positions_ms + r.stats.possible_ms;
      refine[k] += r.stats.refine_ms;
      total[k] += r.stats.total_ms;
      detected += static_cast<double>(r.detected.size());
    }
    ++runs;
  }
  for (auto* v : {&positions, &refine, &total})
    for (double& x : *v) x /= static_cast<double>(runs);
  state.counters["frames"] = static_cast<double>(n);
  state.counters["positions_ms_med"] = median_of(positions);
  state.counters["refine_verify_ms_med"] = median_of(refine);
  state.counters["after_features_ms_med"] = median_of(total);
  state.counters["detected_per_frame"] = detected / static_cast<double>(n);
}

}  // namespace

BENCHMARK(BM_ExtractFeaturesHeapFrames)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RecognizeHeapFrames)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RecognizeAfterFeaturesHeapFrames)->Unit(benchmark::kMillisecond);
