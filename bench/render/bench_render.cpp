// Render time per 640x480 frame for a bin of 20 casting-like objects (~1.5k triangles each):
// ideal render, sensor model, and the visibility pass. `--dump DIR` also writes the images.
#include "binpick/core/depth_image.hpp"
#include "binpick/render/range_finder.hpp"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

namespace binpick {
namespace {

// A box whose every face is an n x n grid, so the triangle count is like a real casting's.
TriangleMesh grid_box(const Eigen::Vector3d& half, int n) {
  TriangleMesh m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const int base = static_cast<int>(m.vertices.size());
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = sign * half[axis];
          p[a] = half[a] * (2.0 * i / n - 1.0);
          p[b] = half[b] * (2.0 * j / n - 1.0);
          m.vertices.push_back(p);
        }
      }
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const int q00 = base + i * (n + 1) + j, q10 = q00 + (n + 1), q01 = q00 + 1, q11 = q10 + 1;
          // a x b = axis direction, so (q00, q10, q11) is counter-clockwise seen from +axis.
          if (sign > 0) {
            m.triangles.emplace_back(q00, q10, q11);
            m.triangles.emplace_back(q00, q11, q01);
          } else {
            m.triangles.emplace_back(q00, q11, q10);
            m.triangles.emplace_back(q00, q01, q11);
          }
        }
      }
    }
  }
  return m;
}

TriangleMesh cylinder(double radius, double height, int segments, int stacks) {
  TriangleMesh m;
  for (int s = 0; s <= stacks; ++s) {
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * M_PI * k / segments;
      m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), height * s / stacks - 0.5 * height);
    }
  }
  for (int s = 0; s < stacks; ++s) {
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      const int a = s * segments + k, b = s * segments + k1, c = (s + 1) * segments + k1, d = (s + 1) * segments + k;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(a, c, d);
    }
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -0.5 * height);
  const int top = bottom + 1;
  m.vertices.emplace_back(0, 0, 0.5 * height);
  for (int k = 0; k < segments; ++k) {
    const int k1 = (k + 1) % segments;
    m.triangles.emplace_back(bottom, k1, k);
    m.triangles.emplace_back(top, stacks * segments + k, stacks * segments + k1);
  }
  return m;
}

TriangleMesh casting_mesh() {
  TriangleMesh m = grid_box({0.04, 0.03, 0.006}, 6);
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(0.0, 0.0, 0.026);
  m.append(cylinder(0.018, 0.04, 32, 10).transformed(X));
  X.translation() = Eigen::Vector3d(0.0, 0.0, 0.016);
  m.append(grid_box({0.035, 0.004, 0.01}, 4).transformed(X));
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.append(grid_box({0.025, 0.004, 0.01}, 4).transformed(X));
  return m;
}

struct BinScene {
  RangeFinder rf{CameraIntrinsics{}, BinParams{}};
  std::vector<RenderInstance> instances;
  Pose X_WC = camera_pose_looking_down({0.0, 0.0, 1.0});
  std::size_t triangles = 0;

  BinScene() {
    const TriangleMesh mesh = casting_mesh();
    triangles = mesh.triangles.size();
    const int id = rf.add_mesh(mesh);
    Rng rng(2024);
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d xyz(-0.15 + 0.3 * uniform01(rng), -0.1 + 0.2 * uniform01(rng), 0.02 + 0.08 * uniform01(rng));
      const Eigen::Vector3d rpy(M_PI * uniform01(rng), M_PI * uniform01(rng), 2 * M_PI * uniform01(rng));
      instances.push_back({id, k + 1, pose_from_xyz_rpy(xyz, rpy)});
    }
    // llvmpipe compiles its shaders on the first draw (~100 ms): not part of a frame's cost, and
    // with --benchmark_min_time=0.1 it would be the only iteration measured.
    Frame f = rf.render(instances, X_WC);
    Rng warm_rng(0);
    (void)rf.sense(f, instances, X_WC, SensorParams{}, warm_rng);
  }
};

BinScene& scene() {
  static BinScene s;
  return s;
}

void BM_RenderIdeal(benchmark::State& state) {
  BinScene& s = scene();
  Frame f;
  for (auto _ : state) {
    s.rf.render(s.instances, s.X_WC, f);
    benchmark::DoNotOptimize(f.depth.depth.data());
  }
  state.counters["triangles_per_object"] = static_cast<double>(s.triangles);
}
BENCHMARK(BM_RenderIdeal)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_SenseLightSection(benchmark::State& state) {
  BinScene& s = scene();
  const Frame f = s.rf.render(s.instances, s.X_WC);
  const SensorParams p;  // light-section defaults
  Rng rng(1);
  DepthImage d;  // reused, as in the pick loop
  for (auto _ : state) {
    s.rf.sense(f, s.instances, s.X_WC, p, rng, d);
    benchmark::DoNotOptimize(d.depth.data());
  }
}
BENCHMARK(BM_SenseLightSection)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_FrameLightSection(benchmark::State& state) {
  BinScene& s = scene();
  const SensorParams p;
  Rng rng(1);
  Frame f;
  DepthImage d;
  for (auto _ : state) {
    s.rf.render(s.instances, s.X_WC, f);
    s.rf.sense(f, s.instances, s.X_WC, p, rng, d);
    benchmark::DoNotOptimize(d.depth.data());
  }
}
BENCHMARK(BM_FrameLightSection)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_Visibility20(benchmark::State& state) {
  BinScene& s = scene();
  const Frame f = s.rf.render(s.instances, s.X_WC);
  for (auto _ : state) {
    auto v = s.rf.visibility(f, s.instances, s.X_WC);
    benchmark::DoNotOptimize(v.data());
  }
}
BENCHMARK(BM_Visibility20)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// The same when every object has moved since the last call: each is drawn alone again (the
// remembered counts of unmoved objects, as in BM_Visibility20, cost almost nothing).
void BM_Visibility20AllMoved(benchmark::State& state) {
  BinScene& s = scene();
  const Frame f = s.rf.render(s.instances, s.X_WC);
  std::vector<RenderInstance> moved = s.instances;
  static double shift = 0.0;  // kept across repetitions: a repeated pose would be remembered
  for (auto _ : state) {
    shift += 1e-9;  // a new pose, the same picture
    for (std::size_t i = 0; i < moved.size(); ++i)
      moved[i].X_WO.translation().x() = s.instances[i].X_WO.translation().x() + shift;
    auto v = s.rf.visibility(f, moved, s.X_WC);
    benchmark::DoNotOptimize(v.data());
  }
}
BENCHMARK(BM_Visibility20AllMoved)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void dump(const std::filesystem::path& dir) {
  BinScene& s = scene();
  std::filesystem::create_directories(dir);
  const Frame f = s.rf.render(s.instances, s.X_WC);
  Camera camera{CameraIntrinsics{}, s.X_WC};
  write_depth_colormap_png(f.depth, dir / "ideal_colormap.png");
  write_label_png(f.label, dir / "label.png");
  Rng rng(1);
  const DepthImage light = s.rf.sense(f, s.instances, s.X_WC, SensorParams{}, rng);
  write_depth_colormap_png(light, dir / "light_section_colormap.png");
  const DepthImage kinect = s.rf.sense(f, s.instances, s.X_WC, sensor_preset(SensorPreset::kKinectLike), rng);
  write_depth_colormap_png(kinect, dir / "kinect_like_colormap.png");
  write_depth_png(light, dir / "light_section_depth.png");
  write_camera_json(camera, 0.1, dir / "camera.json");
  write_ply(light, camera, dir / "light_section.ply");
  const auto vis = s.rf.visibility(f, s.instances, s.X_WC);
  for (const auto& v : vis)
    spdlog::info("label {}: visible {} of {} px ({:.2f})", v.label, v.visible_pixels, v.unoccluded_pixels, v.fraction);
  spdlog::info("ideal valid {} px, light-section valid {} px", f.depth.valid_count(), light.valid_count());
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--dump") == 0) {
      binpick::dump(argv[i + 1]);
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
namespace binpick {
namespace {
// Fixed cost per frame: clears, read-back and conversion, with only the bin drawn.
void BM_RenderBinOnly(benchmark::State& state) {
  BinScene& s = scene();
  Frame f;
  for (auto _ : state) {
    s.rf.render({}, s.X_WC, f);
    benchmark::DoNotOptimize(f.depth.depth.data());
  }
}
BENCHMARK(BM_RenderBinOnly)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
}  // namespace
}  // namespace binpick
namespace binpick {
namespace {
// The per-pixel sensor loop alone (no emitter pass).
void BM_SenseLoopWithoutShadow(benchmark::State& state) {
  BinScene& s = scene();
  const Frame f = s.rf.render(s.instances, s.X_WC);
  SensorParams p;
  p.shadow = false;
  Rng rng(1);
  DepthImage d;  // reused, as in the pick loop
  for (auto _ : state) {
    s.rf.sense(f, s.instances, s.X_WC, p, rng, d);
    benchmark::DoNotOptimize(d.depth.data());
  }
}
BENCHMARK(BM_SenseLoopWithoutShadow)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
}  // namespace
}  // namespace binpick
