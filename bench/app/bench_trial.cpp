// Whole bin-clearing trials on the default scene (20 castings, light-section, arm on), and batch
// throughput at 1 and 2 jobs. Target (DESIGN.md §9): a trial ≤ 2 s median on one core.
#include "binpick/app/batch.hpp"
#include "binpick/app/commands.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <vector>

namespace binpick::app {
namespace {

const TrialContext& context() {
  static const TrialContext c = load_context(load_scene_or_default(""));
  return c;
}

// Trials 0..6 of the default scene's seed, each timed in CPU time of this process (run it under
// `taskset -c 0` for "one core"); the figure is their median, the counters are per trial.
void BM_BinClearingTrial(benchmark::State& state) {
  constexpr int kTrials = 7;
  long long picks = 0, successes = 0, cleared = 0, shakes = 0, frames = 0;
  std::vector<double> seconds;
  for (auto _ : state) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const std::clock_t c0 = std::clock();
      const TrialOutput out = run_trial(context(), context().scene.seed, static_cast<std::uint64_t>(trial), {});
      seconds.push_back(static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
      picks += out.record["attempts"].get<long long>();
      successes += out.record["successes"].get<long long>();
      cleared += out.record["cleared"].get<bool>() ? 1 : 0;
      shakes += out.record["shakes"].get<long long>();
      frames += static_cast<long long>(out.record["picks"].size());
    }
  }
  std::sort(seconds.begin(), seconds.end());
  const double n = static_cast<double>(seconds.size());
  state.counters["median_trial_s"] = seconds[seconds.size() / 2];
  double total = 0;
  for (const double s : seconds) total += s;
  state.counters["mean_trial_s"] = total / n;
  state.counters["frames_per_trial"] = static_cast<double>(frames) / n;
  state.counters["ms_per_frame"] = 1e3 * total / static_cast<double>(frames);
  state.counters["attempts_per_trial"] = static_cast<double>(picks) / n;
  state.counters["successes_per_trial"] = static_cast<double>(successes) / n;
  state.counters["cleared_fraction"] = static_cast<double>(cleared) / n;
  state.counters["shakes_per_trial"] = static_cast<double>(shakes) / n;
}
BENCHMARK(BM_BinClearingTrial)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime();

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
