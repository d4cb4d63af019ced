// Speed of extract_features() on a synthetic 640×480 bin view: 20 boxes, roofs (wedges) and r 20 mm
// cylinders on a floor 1 m away, ideal and with 0.5 mm Gaussian range noise. BENCHMARK_MAIN lives
// in bench_main.cpp (shared with bench_recognize.cpp). BINPICK_SIMD=sse2 runs the portable path.
#include "binpick/recognition/features.hpp"

#include "../../recognition/src/simd_level.hpp"
#include "../../tests/recognition/test_features_raycast.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

using binpick::test::Box;
using binpick::test::InfinitePlane;
using binpick::test::RaycastScene;
using binpick::test::RectPatch;
using binpick::test::rot;
using Eigen::Vector3d;

RaycastScene bin_scene(int objects) {
  binpick::Rng rng = binpick::make_rng(42, 0, "bench-features-scene");
  const auto uni = [&rng](double a, double b) { return a + (b - a) * binpick::uniform01(rng); };
  RaycastScene scene;
  scene.planes.push_back(InfinitePlane{Vector3d(0, 0, -1), -1.0});  // floor at 1 m
  for (int k = 0; k < objects; ++k) {
    const Vector3d axis(uni(-1, 1), uni(-1, 1), uni(-1, 1));
    const Eigen::Matrix3d R = rot(axis.normalized(), uni(0.0, 3.14159));
    const Vector3d center(uni(-0.25, 0.25), uni(-0.18, 0.18), uni(0.90, 0.96));
    if (k % 7 == 6) {
      // A cylinder like the casting's boss: r 20 mm.
      scene.cylinders.push_back(binpick::test::Cylinder{center, R.col(0), 0.02, uni(0.03, 0.06)});
    } else if (k % 4 == 3) {
      // A roof: two 60 × 50 mm faces meeting at 120°.
      for (const double s : {-1.0, 1.0}) {
        const Eigen::Matrix3d Rf = R * rot(Vector3d::UnitY(), s * 0.5236);
        scene.rects.push_back(RectPatch{center + Rf.col(0) * (s * 0.03), Rf.col(0), Rf.col(1), 0.03, 0.025});
      }
    } else {
      scene.boxes.push_back(Box{R, center, Vector3d(uni(0.02, 0.04), uni(0.015, 0.03), uni(0.01, 0.025))});
    }
  }
  return scene;
}

const binpick::DepthImage& image(bool noisy) {
  static const binpick::CameraIntrinsics K;
  static const binpick::DepthImage ideal = binpick::test::render(bin_scene(20), K);
  static const binpick::DepthImage noise = [] {
    binpick::Rng rng = binpick::make_rng(42, 0, "bench-features-noise");
    return binpick::test::render(bin_scene(20), K, 0.0005, &rng);
  }();
  return noisy ? noise : ideal;
}

void run(benchmark::State& state, bool noisy) {
  const binpick::CameraIntrinsics K;
  const binpick::RecognitionParams params;
  const binpick::DepthImage& depth = image(noisy);
  double normals_ms = 0.0, regions_ms = 0.0, planes = 0.0, cylinders = 0.0;
  for (auto _ : state) {
    const binpick::recognition::SceneFeatures f = binpick::recognition::extract_features(depth, K, params);
    benchmark::DoNotOptimize(f.planes.data());
    normals_ms += f.normals_ms;
    regions_ms += f.regions_ms;
    planes = static_cast<double>(f.planes.size());
    cylinders = static_cast<double>(f.cylinders.size());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["normals_ms"] = normals_ms / n;
  state.counters["regions_ms"] = regions_ms / n;
  state.counters["total_ms"] = (normals_ms + regions_ms) / n;
  state.counters["planes"] = planes;
  state.counters["cylinders"] = cylinders;
  // Which vector build ran (0 SSE2, 1 AVX2, 2 AVX-512; BINPICK_SIMD caps it), for comparing runs.
  state.counters["simd_level"] = static_cast<double>(binpick::recognition::detail::simd_level());
}

void BM_ExtractFeatures20Ideal(benchmark::State& state) { run(state, false); }
void BM_ExtractFeatures20Noise05mm(benchmark::State& state) { run(state, true); }

}  // namespace

BENCHMARK(BM_ExtractFeatures20Ideal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExtractFeatures20Noise05mm)->Unit(benchmark::kMillisecond);
