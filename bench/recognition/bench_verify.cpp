// Speed of depth_support() (verification, the largest share of recognition after the features) on
// rendered heap frames: the casting's fine samples against each frame at the detected poses and at
// poses shifted and turned off them (most hypotheses verification sees are wrong ones). Frames as
// in bench_heap_frames.cpp (BINPICK_BENCH_FRAMES); without them the benchmark is skipped.
#include "binpick/core/depth_image.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/core/source_paths.hpp"
#include "binpick/recognition/recognize.hpp"
#include "../../recognition/src/search_samples.hpp"
#include "../../recognition/src/verify.hpp"
#include "heap_frames.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

struct Case {
  binpick::DepthImage depth;
  binpick::CameraIntrinsics intrinsics;
  std::vector<binpick::Pose> poses;  // X_CO
};

const std::vector<Case>& heap_cases() {
  static const std::vector<Case> cases = [] {
    std::vector<Case> out;
    if (binpick::bench::heap_frames().empty()) return out;
    const std::filesystem::path root = BINPICK_SOURCE_DIR;
    const std::vector<binpick::ObjectModel> models = {binpick::load_model(root / "models/casting/casting.yaml")};
    const binpick::RecognitionParams params = binpick::load_scene(root / "scenes/default.yaml").recognition;
    for (const auto& f : binpick::bench::heap_frames()) {
      Case c{f.depth, f.intrinsics, {}};
      const auto r = binpick::recognition::recognize(models, c.depth, f.camera, params);
      for (const auto& d : r.detected) {
        const binpick::Pose X_CO = f.camera.X_WC.inverse() * d.X_WO;
        for (int k = 0; k < 8; ++k) {  // the pose, then shifted up to 12 mm and turned up to 0.35 rad
          binpick::Pose X = X_CO;
          X.translation() += 0.003 * k * Eigen::Vector3d(k % 2 ? 1.0 : -1.0, k % 3 ? 0.5 : -0.5, k % 4 ? 0.3 : -0.3);
          X.linear() = X.linear() * Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d(1.0, k % 2, 0.5).normalized()).toRotationMatrix();
          c.poses.push_back(X);
        }
      }
      out.push_back(std::move(c));
    }
    return out;
  }();
  return cases;
}

// Arg 0: the fine samples (4 mm, verification and ranking), 1: the coarse ones (8 mm, placing and
// gating), with the inlier pixels kept when Arg 1 is 1. BINPICK_SIMD=sse2 runs the portable path.
void BM_DepthSupportHeapFrames(benchmark::State& state) {
  const std::vector<Case>& cases = heap_cases();
  if (cases.empty()) {
    state.SkipWithError("set BINPICK_BENCH_FRAMES to a folder of rendered frames (heap_recall.py --cache <dir>/<preset>)");
    return;
  }
  const std::filesystem::path root = BINPICK_SOURCE_DIR;
  const binpick::ObjectModel model = binpick::load_model(root / "models/casting/casting.yaml");
  const binpick::recognition::SurfaceSamples samples =
      binpick::recognition::sample_surface(model, state.range(0) == 0 ? 0.004 : 0.008);
  const bool keep_pixels = state.range(1) != 0;
  long long calls = 0, inliers = 0;
  for (auto _ : state)
    for (const Case& c : cases)
      for (const binpick::Pose& X : c.poses) {
        const auto s = binpick::recognition::depth_support(samples, X, c.depth, c.intrinsics, 0.004, 0.005, keep_pixels);
        inliers += s.inliers;
        ++calls;
      }
  benchmark::DoNotOptimize(inliers);
  state.counters["samples_per_call"] = static_cast<double>(samples.p_O.size());
  state.counters["ns_per_sample"] = benchmark::Counter(static_cast<double>(calls) * static_cast<double>(samples.p_O.size()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["inliers_per_call"] = static_cast<double>(inliers) / static_cast<double>(std::max(1LL, calls));
}

// The coarse samples a face search reads at each pose (samples_for_search, as recognize() asks for
// them: turns about a point near the object's centre and small shifts).
void BM_SamplesForSearchHeapFrames(benchmark::State& state) {
  const std::vector<Case>& cases = heap_cases();
  if (cases.empty()) {
    state.SkipWithError("set BINPICK_BENCH_FRAMES to a folder of rendered frames (heap_recall.py --cache <dir>/<preset>)");
    return;
  }
  const binpick::ObjectModel model =
      binpick::load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml");
  const binpick::recognition::SurfaceSamples samples = binpick::recognition::sample_surface(model, 0.008);
  long long calls = 0, kept = 0;
  for (auto _ : state)
    for (const Case& c : cases)
      for (const binpick::Pose& X : c.poses) {
        kept += static_cast<long long>(
            binpick::recognition::samples_for_search(samples, X, X.translation(), 0.19, 0.0043).p_O.size());
        ++calls;
      }
  state.counters["samples_per_call"] = static_cast<double>(samples.p_O.size());
  state.counters["kept_per_call"] = static_cast<double>(kept) / static_cast<double>(std::max(1LL, calls));
  state.counters["ns_per_sample"] = benchmark::Counter(static_cast<double>(calls) * static_cast<double>(samples.p_O.size()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_SampleSurfaceReference(benchmark::State& state) {
  const binpick::ObjectModel model =
      binpick::load_model(std::filesystem::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml");
  std::size_t n = 0;
  for (auto _ : state) n = binpick::recognition::sample_surface(model, 0.0015).p_O.size();
  state.counters["samples"] = static_cast<double>(n);
}

}  // namespace

BENCHMARK(BM_DepthSupportHeapFrames)->Args({0, 0})->Args({0, 1})->Args({1, 0})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SamplesForSearchHeapFrames)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleSurfaceReference)->Unit(benchmark::kMillisecond);
