// Whole bin-clearing trials on the default scene (20 castings, light-section, arm on), and batch
// throughput at 1 and 2 jobs. Target (DESIGN.md §9): a trial ≤ 2 s median on one core.
#include "binpick/app/batch.hpp"
#include "binpick/app/commands.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

namespace binpick::app {
namespace {

const TrialContext& context() {
  static const TrialContext c = load_context(load_scene_or_default(""));
  return c;
}

void BM_BinClearingTrial(benchmark::State& state) {
  std::uint64_t trial = 0;
  long long picks = 0, successes = 0, cleared = 0, shakes = 0;
  for (auto _ : state) {
    const TrialOutput out = run_trial(context(), context().scene.seed, trial++, {});
    picks += out.record["attempts"].get<long long>();
    successes += out.record["successes"].get<long long>();
    cleared += out.record["cleared"].get<bool>() ? 1 : 0;
    shakes += out.record["shakes"].get<long long>();
  }
  state.counters["attempts_per_trial"] = benchmark::Counter(static_cast<double>(picks), benchmark::Counter::kAvgIterations);
  state.counters["successes_per_trial"] = benchmark::Counter(static_cast<double>(successes), benchmark::Counter::kAvgIterations);
  state.counters["cleared_fraction"] = benchmark::Counter(static_cast<double>(cleared), benchmark::Counter::kAvgIterations);
  state.counters["shakes_per_trial"] = benchmark::Counter(static_cast<double>(shakes), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_BinClearingTrial)->Unit(benchmark::kMillisecond)->Iterations(5)->Repetitions(1);

void BM_BatchThroughput(benchmark::State& state) {
  BatchOptions options;
  options.trials = 4;
  options.jobs = static_cast<int>(state.range(0));
  options.out_dir = std::filesystem::temp_directory_path() / "binpick_bench_batch";
  double per_hour = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(options.out_dir);
    const auto t0 = std::chrono::steady_clock::now();
    (void)run_batch(context(), options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    per_hour = 3600.0 * options.trials / s;
  }
  state.counters["trials_per_hour"] = per_hour;
}
BENCHMARK(BM_BatchThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace binpick::app

BENCHMARK_MAIN();
