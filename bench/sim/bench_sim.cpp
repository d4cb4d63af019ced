// Physics benchmarks: drop-and-settle of 20, 50 and 100 casting-like parts and project castings,
// World construction with and without a shared PhysicsModel, the paper-sim layout, one pick
// execution (physical and kinematic) in a settled heap of 20 castings, and the physics of whole
// trials on the default scene (drop, shakes, picks).
#include "binpick/core/mesh.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/core/source_paths.hpp"
#include "binpick/sim/physics_model.hpp"
#include "binpick/sim/world.hpp"

#include "../../tests/sim/sim_fixtures.hpp"

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <ctime>
#include <filesystem>

namespace {

using namespace binpick;

void BM_HeapDropAndSettle(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  const int n = static_cast<int>(state.range(0));
  const Scene scene = sim_test::make_scene(n);
  const ObjectModel casting = sim_test::make_casting_model();
  std::uint64_t trial = 0;
  double sim_time = 0, steps = 0, settled = 0, moving = 0, pen = 0, pairs = 0, verts = 0;
  for (auto _ : state) {
    sim::World world(scene, {casting});
    Rng rng = make_rng(1, trial++, "drop");
    const sim::SettleReport r = world.populate(rng);
    sim_time += r.settle_time;
    steps += r.steps;
    settled += r.settled ? 1 : 0;
    moving += static_cast<double>(r.still_moving.size());
    // Where the time goes and whether the heap is physical: contacts and interpenetration at rest.
    const sim::ContactStats stats = world.contact_stats();
    pen = std::max(pen, stats.max_penetration);
    pairs += stats.object_pairs;
    verts = world.hull_vertex_count(0);
    benchmark::DoNotOptimize(world.ground_truth());
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["sim_s"] = sim_time / iters;
  state.counters["steps"] = steps / iters;
  state.counters["settled_frac"] = settled / iters;
  state.counters["still_moving"] = moving / iters;
  state.counters["max_pen_mm"] = 1000.0 * pen;
  state.counters["obj_pairs"] = pairs / iters;
  state.counters["hull_verts"] = verts;
}
BENCHMARK(BM_HeapDropAndSettle)->Arg(20)->Iterations(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeapDropAndSettle)->Arg(50)->Iterations(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeapDropAndSettle)->Arg(100)->Iterations(1)->Unit(benchmark::kMillisecond);

/// The project's casting model (models/casting), when it loads. 100 of them (18 dm^3 of solid)
/// exceed half the default 0.40 x 0.30 x 0.20 m bin, so that case uses a 0.50 x 0.40 x 0.30 m bin.
void BM_HeapDropAndSettleModelsCasting(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  const std::filesystem::path file = std::filesystem::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml";
  ObjectModel casting;
  try {
    casting = load_model(file);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const int n = static_cast<int>(state.range(0));
  Scene scene = sim_test::make_scene(n);
  if (n > 50) scene.bin.inner_size = {0.50, 0.40, 0.30};
  std::uint64_t trial = 0;
  double sim_time = 0, steps = 0, settled = 0, moving = 0, pen = 0;
  for (auto _ : state) {
    sim::World world(scene, {casting});
    Rng rng = make_rng(1, trial++, "drop");
    const sim::SettleReport r = world.populate(rng);
    sim_time += r.settle_time;
    steps += r.steps;
    settled += r.settled ? 1 : 0;
    moving += static_cast<double>(r.still_moving.size());
    pen = std::max(pen, world.contact_stats().max_penetration);
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["sim_s"] = sim_time / iters;
  state.counters["steps"] = steps / iters;
  state.counters["settled_frac"] = settled / iters;
  state.counters["still_moving"] = moving / iters;
  state.counters["max_pen_mm"] = 1000.0 * pen;
}
BENCHMARK(BM_HeapDropAndSettleModelsCasting)->Arg(20)->Iterations(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeapDropAndSettleModelsCasting)->Arg(50)->Iterations(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeapDropAndSettleModelsCasting)->Arg(100)->Iterations(1)->Unit(benchmark::kMillisecond);

/// A World per trial: range(0) = 0 compiles the models' physics in the World (hulls, primitive
/// fits, decompositions, Bullet shapes: what every trial did before the batch shared them), 1
/// shares one PhysicsModel compiled outside the loop. range(1) = 0: the default scene (project
/// castings, given convex parts); 1: a T-LESS part decomposed from its mesh (../shared/assets).
void BM_WorldConstruction(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  const bool shared = state.range(0) != 0;
  Scene scene;
  std::vector<ObjectModel> models;
  try {
    scene = load_scene(std::filesystem::path(BINPICK_SOURCE_DIR) / "scenes/default.yaml");
    if (state.range(1) == 0) {
      for (const auto& spec : scene.objects) models.push_back(load_model(spec.model));
    } else {
      const std::filesystem::path file = std::filesystem::path(BINPICK_SOURCE_DIR) / "../shared/assets/tless_subset/obj_05.stl";
      if (!std::filesystem::exists(file)) {
        state.SkipWithError(("absent: " + file.string()).c_str());
        return;
      }
      ObjectModel model;
      model.name = "tless_obj_05";
      model.mesh = load_mesh(file, 0.001);
      model.mass = 0.05;
      models = {model};
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const std::shared_ptr<const sim::PhysicsModel> physics = shared ? sim::compile_physics(scene, models) : nullptr;
  for (auto _ : state) {
    if (shared) {
      sim::World world(scene, physics);
      benchmark::DoNotOptimize(world.in_bin());
    } else {
      sim::World world(scene, models);
      benchmark::DoNotOptimize(world.in_bin());
    }
  }
  state.counters["shared"] = shared ? 1 : 0;
}
BENCHMARK(BM_WorldConstruction)->Args({0, 0})->Args({1, 0})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WorldConstruction)->Args({0, 1})->Args({1, 1})->Iterations(3)->Unit(benchmark::kMicrosecond);

void BM_PaperSimLayout(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  const Scene scene = sim_test::make_scene(20, LayoutKind::kPaperSim);
  const ObjectModel casting = sim_test::make_casting_model();
  std::uint64_t trial = 0;
  for (auto _ : state) {
    sim::World world(scene, {casting});
    Rng rng = make_rng(1, trial++, "layout");
    benchmark::DoNotOptimize(world.populate(rng));
  }
}
BENCHMARK(BM_PaperSimLayout)->Iterations(4)->Unit(benchmark::kMillisecond);

/// Top-down pick at the true grasp (ground truth, as the `known` condition) of the highest object
/// whose grasp axis is within 20° of level (one a top-down gripper can hold); null plan when none.
PickPlan plan_for(const sim::World& world, const GripperModel& gripper) {
  const auto gt = world.ground_truth();
  const GraspPoint& g = world.models()[0].grasps[0];
  const sim::ObjectState* top = nullptr;
  for (const auto& s : gt) {
    if (!s.in_bin || std::abs((s.X_WO.linear() * g.jaw_axis_O()).z()) > 0.34) continue;
    if (top == nullptr || s.X_WO.translation().z() > top->X_WO.translation().z()) top = &s;
  }
  PickPlan plan;
  if (top == nullptr) return plan;
  const Eigen::Vector3d c = top->X_WO * g.center_O();
  Eigen::Vector3d jaw = top->X_WO.linear() * g.jaw_axis_O();
  jaw.z() = 0;
  jaw.normalize();
  Pose X = Pose::Identity();
  X.linear().col(2) = -Eigen::Vector3d::UnitZ();
  X.linear().col(1) = jaw;
  X.linear().col(0) = jaw.cross(-Eigen::Vector3d::UnitZ());
  plan.found = true;
  plan.jaw_opening = std::min(gripper.max_opening, g.jaw_opening);
  for (int k = 125; k >= 0; --k) {
    X.translation() = c + Eigen::Vector3d(0, 0, 0.002 * k);
    plan.approach.push_back(Waypoint{X, {}, {}});
  }
  for (int k = 1; k <= 125; ++k) {
    X.translation() = c + Eigen::Vector3d(0, 0, 0.002 * k);
    plan.lift.push_back(Waypoint{X, {}, {}});
  }
  plan.X_WG_grasp = plan.approach.back().X_WG;
  return plan;
}

/// One pick execution in a settled heap of 20 castings (models/casting) on one core: sweep, then
/// close, lift, release and resettle (physical, range(0) = 1) or capture, removal and resettle
/// (kinematic, 0). Each iteration drops a new heap (not timed); the figure of merit is the median
/// thread CPU time per pick (`median_ms`), with the outcome fractions.
void BM_PickExecution(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  const std::filesystem::path file = std::filesystem::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml";
  ObjectModel casting;
  try {
    casting = load_model(file);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  Scene scene = sim_test::make_scene(20);
  scene.bin.inner_size = {0.50, 0.40, 0.20};  // the default scene's bin
  const auto physics = sim::compile_physics(scene, {casting});
  ExecutionParams params;
  params.mode = state.range(0) == 1 ? ExecutionMode::kPhysical : ExecutionMode::kKinematic;
  const GripperModel gripper;
  const auto now = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
  };
  std::vector<double> ms;
  double successes = 0, collisions = 0, resettle_steps = 0, picks = 0;
  std::uint64_t trial = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::World world(scene, physics);
    Rng rng = make_rng(2, trial++, "drop");
    world.populate(rng);
    const PickPlan plan = plan_for(world, gripper);
    state.ResumeTiming();
    if (!plan.found) continue;
    const double t0 = now();
    const sim::PickOutcome out = world.execute_pick(plan, gripper, params);
    ms.push_back(now() - t0);
    ++picks;
    successes += out.kind == sim::PickOutcome::kSuccess ? 1 : 0;
    collisions += out.kind == sim::PickOutcome::kCollision ? 1 : 0;
    resettle_steps += out.resettle.steps;
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms.empty() ? 0.0 : ms[ms.size() / 2];
  state.counters["picks"] = picks;
  state.counters["success_frac"] = successes / std::max(1.0, picks);
  state.counters["collision_frac"] = collisions / std::max(1.0, picks);
  state.counters["resettle_steps"] = resettle_steps / std::max(1.0, picks);
}
BENCHMARK(BM_PickExecution)->Arg(0)->Arg(1)->Iterations(15)->Unit(benchmark::kMillisecond);

/// The physics of bin-clearing trials on the default scene (scenes/default.yaml: 20 project
/// castings, 1 m/s shakes): drop, then alternately a shake and a successful pick (the highest
/// casting removed, the pile resettled) until the bin is empty, timed per kind of operation. No
/// recognition or planning, so the figures isolate the simulator's share of a trial.
void BM_TrialPhysics(benchmark::State& state) {
  spdlog::set_level(spdlog::level::err);
  Scene scene;
  std::vector<ObjectModel> models;
  try {
    scene = load_scene(std::filesystem::path(BINPICK_SOURCE_DIR) / "scenes/default.yaml");
    for (const auto& spec : scene.objects) models.push_back(load_model(spec.model));
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  // Thread CPU time: the machine is shared, and wall time would count the other processes.
  const auto now = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
  };
  const auto ms = [&](double t0) { return now() - t0; };
  double drop_ms = 0, shake_ms = 0, pick_ms = 0, shakes = 0, picks = 0, settled = 0;
  double drop_steps = 0, shake_steps = 0, resettle_steps = 0;
  std::uint64_t trial = 0;
  for (auto _ : state) {
    sim::World world(scene, models);
    Rng drop = make_rng(scene.seed, trial, "drop");
    Rng shake = make_rng(scene.seed, trial, "shake");
    ++trial;
    double t0 = now();
    const sim::SettleReport populated = world.populate(drop);
    drop_ms += ms(t0);
    drop_steps += populated.steps;
    for (int k = 0; !world.in_bin().empty(); ++k) {
      if (k > 0) {
        t0 = now();
        shake_steps += world.shake(shake, scene.loop.shake_speed).steps;
        shake_ms += ms(t0);
        ++shakes;
        if (world.in_bin().empty()) break;
      }
      // A successful pick as execute_pick ends it: the target leaves, the pile resettles.
      const auto gt = world.ground_truth();
      int top = -1;
      for (const auto& o : gt) {
        if (o.in_bin && (top < 0 || o.X_WO.translation().z() > gt[static_cast<std::size_t>(top)].X_WO.translation().z()))
          top = o.id;
      }
      t0 = now();
      world.remove(top);
      const sim::SettleReport r = world.settle();
      pick_ms += ms(t0);
      ++picks;
      settled += r.settled ? 1 : 0;
      resettle_steps += r.steps;
    }
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["drop_ms"] = drop_ms / iters;
  state.counters["drop_steps"] = drop_steps / iters;
  state.counters["shake_ms"] = shake_ms / std::max(1.0, shakes);
  state.counters["shake_steps"] = shake_steps / std::max(1.0, shakes);
  state.counters["pick_ms"] = pick_ms / std::max(1.0, picks);
  state.counters["resettle_steps"] = resettle_steps / std::max(1.0, picks);
  state.counters["picks"] = picks / iters;
  state.counters["resettled_frac"] = settled / std::max(1.0, picks);
}
BENCHMARK(BM_TrialPhysics)->Iterations(4)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
