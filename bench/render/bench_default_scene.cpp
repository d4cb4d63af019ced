// Render and sensing per frame of the default scene as a trial sees it: 20 castings
// (models/casting, 132 triangles each) dropped and settled by the physics with the scene's seed,
// the scene's camera and light-section sensor. Target (DESIGN.md §9): render + sensing ≤ 10 ms.
#include "binpick/core/model_io.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/core/source_paths.hpp"
#include "binpick/render/range_finder.hpp"
#include "binpick/sim/world.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace binpick {
namespace {

struct DefaultFrame {
  Scene scene = load_scene(BINPICK_SOURCE_DIR "/scenes/default.yaml");
  std::vector<ObjectModel> models;
  std::vector<sim::ObjectState> in_bin;
  Pose X_WC = Pose::Identity();

  DefaultFrame() {
    for (const auto& spec : scene.objects) models.push_back(load_model(spec.model));
    sim::World world(scene, models);
    Rng drop_rng = make_rng(scene.seed, 0, "drop");
    (void)world.populate(drop_rng);
    for (const auto& s : world.ground_truth())
      if (s.in_bin) in_bin.push_back(s);
    X_WC = scene.make_camera().X_WC;
  }
};

const DefaultFrame& frame() {
  static const DefaultFrame f;
  return f;
}

// A range finder as a trial builds it (the bin, one mesh per model) and the frame's instances.
struct Sensor {
  RangeFinder rf;
  std::vector<RenderInstance> instances;
  explicit Sensor(const DefaultFrame& f) : rf(f.scene.camera.intrinsics, f.scene.bin) {
    std::vector<int> mesh_of_model;
    for (const auto& m : f.models) mesh_of_model.push_back(rf.add_mesh(m.mesh));
    for (const auto& s : f.in_bin) instances.push_back({mesh_of_model[static_cast<std::size_t>(s.model)], s.id + 1, s.X_WO});
    // The first draws compile llvmpipe's shader variants: once per context, not per frame.
    Frame ideal = rf.render(instances, f.X_WC);
    Rng rng(0);
    (void)rf.sense(ideal, instances, f.X_WC, f.scene.sensor, rng);
  }
};

void BM_DefaultSceneRender(benchmark::State& state) {
  const DefaultFrame& f = frame();
  Sensor s(f);
  Frame ideal;
  for (auto _ : state) {
    s.rf.render(s.instances, f.X_WC, ideal);
    benchmark::DoNotOptimize(ideal.depth.depth.data());
  }
  state.counters["objects"] = static_cast<double>(s.instances.size());
}
BENCHMARK(BM_DefaultSceneRender)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_DefaultSceneSense(benchmark::State& state) {
  const DefaultFrame& f = frame();
  Sensor s(f);
  const Frame ideal = s.rf.render(s.instances, f.X_WC);
  Rng rng(1);
  DepthImage depth;
  for (auto _ : state) {
    s.rf.sense(ideal, s.instances, f.X_WC, f.scene.sensor, rng, depth);
    benchmark::DoNotOptimize(depth.depth.data());
  }
}
BENCHMARK(BM_DefaultSceneSense)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// What a trial pays per frame before recognition (the target's figure).
void BM_DefaultSceneFrame(benchmark::State& state) {
  const DefaultFrame& f = frame();
  Sensor s(f);
  Rng rng(1);
  Frame ideal;
  DepthImage depth;
  for (auto _ : state) {
    s.rf.render(s.instances, f.X_WC, ideal);
    s.rf.sense(ideal, s.instances, f.X_WC, f.scene.sensor, rng, depth);
    benchmark::DoNotOptimize(depth.depth.data());
  }
}
BENCHMARK(BM_DefaultSceneFrame)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// What a trial pays once for its range finder: the context, the shaders, the meshes and the
// first frame (llvmpipe compiles its shader variants on first use).
void BM_DefaultSceneRangeFinderSetup(benchmark::State& state) {
  const DefaultFrame& f = frame();
  for (auto _ : state) {
    Sensor s(f);
    benchmark::DoNotOptimize(&s);
  }
}
BENCHMARK(BM_DefaultSceneRangeFinderSetup)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
}  // namespace binpick
