// Grasp synthesis time (target: seconds, not minutes, on the largest T-LESS mesh): the casting
// (132 triangles) and T-LESS obj_05 (25 614 triangles, read from ../shared/assets when present),
// each with the default gripper and parameters. Model extraction is outside the timed loop.
#include "binpick/core/grasp_synthesis.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/source_paths.hpp"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <filesystem>

namespace binpick {
namespace {

namespace fs = std::filesystem;

void run(benchmark::State& state, const ObjectModel& model) {
  std::size_t grasps = 0;
  for (auto _ : state) {
    const GraspSynthesis result = synthesize_grasps(model, GripperModel{});
    grasps = result.grasps.size();
    benchmark::DoNotOptimize(grasps);
  }
  state.counters["triangles"] = static_cast<double>(model.mesh.triangles.size());
  state.counters["grasps"] = static_cast<double>(grasps);
}

void BM_GraspSynthesisCasting(benchmark::State& state) {
  static const ObjectModel model = load_model(fs::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml");
  run(state, model);
}
BENCHMARK(BM_GraspSynthesisCasting)->Unit(benchmark::kMillisecond);

void BM_GraspSynthesisTlessObj05(benchmark::State& state) {
  const fs::path mesh = fs::path(BINPICK_SOURCE_DIR) / "../shared/assets/tless_subset/obj_05.stl";
  if (!fs::exists(mesh)) {
    state.SkipWithError("../shared/assets/tless_subset/obj_05.stl not present");
    return;
  }
  spdlog::set_level(spdlog::level::err);  // the mesh is open: extraction warns once
  static const ObjectModel model = extract_model(load_mesh(mesh, 0.001), "obj_05");
  run(state, model);
}
BENCHMARK(BM_GraspSynthesisTlessObj05)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace binpick

BENCHMARK_MAIN();
