// Seeded Monte-Carlo batches (`binpick trials`, `binpick gate`, `binpick merge`): trial i uses
// (seed, i) only, so results do not depend on the number of jobs, the order of completion or the
// machine. A batch may be split into shards (manifest.hpp: shard K of M holds the indices
// i mod M == K - 1), run anywhere, and merged into the files one process would have written.
//
// A trials folder holds run.json (the manifest), trials.jsonl (one deterministic record per
// trial, in index order, each line written whole and checked), summary.json (a function of
// trials.jsonl and the manifest only, so byte-identical however the batch was run), and the
// wall-clock side: timings.jsonl and timing_summary.json (median per stage, throughput).
#pragma once

#include "binpick/app/manifest.hpp"
#include "binpick/app/stats.hpp"
#include "binpick/app/trial.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick::app {

struct BatchOptions {
  int trials = 10;  ///< N, of the whole batch (a shard runs its part of them)
  std::uint64_t seed = 1;
  int jobs = 1;
  std::optional<Condition> condition;
  std::optional<ExecutionMode> mode;
  std::filesystem::path out_dir = "binpick-trials";
  bool resume = false;
  Shard shard;
  /// The bytes the scene was parsed from, for its hash; empty = read context.scene.source.
  std::string scene_yaml;
  /// SIGINT/SIGTERM stop the batch after the trials in progress (the CLI sets it).
  bool stop_on_signal = false;
  /// A BOP dataset folder (bop.hpp; empty = none): camera.json and models/ first, then each trial
  /// as scene test/NNNNNN (NNNNNN = trial index) once it is complete. A new batch needs a folder
  /// that is missing or empty; --resume needs the scenes of the trials already done.
  std::filesystem::path bop_dir;
};

struct BatchResult {
  Json summary;               ///< what summary.json holds
  Json timing_summary;        ///< what timing_summary.json holds
  int stopped_by_signal = 0;  ///< SIGINT or SIGTERM when the batch stopped early, else 0
};

/// Aggregates trial records (and optional timing records) into the summary: pick success rate
/// and bin clearance with Wilson 95 % intervals, collisions per pick by what was hit, each failure
/// mode's rate per pick with its Wilson interval, pile disturbance, median time per stage (only with
/// timings).
Json summarize(const std::vector<Json>& records, const std::vector<Json>& timings);

/// Median wall-clock time per stage over timing records: {"drop_ms": ..., "trial_ms": ...}.
Json summarize_timings(const std::vector<Json>& timings);

/// summary.json of a batch folder: summarize(records, {}) with the batch's seed and condition, and
/// the shard when M > 1. Deterministic: the same records give the same bytes.
Json batch_summary(const std::vector<Json>& records, const Manifest& manifest);

/// Runs (or resumes) a batch or one shard of it; writes out_dir/{run.json, trials.jsonl,
/// timings.jsonl, summary.json, timing_summary.json}. Throws InputError when --resume finds no
/// run.json or a run of another batch or shard (other scene content, version, seed, condition,
/// trial count); std::runtime_error naming the file when a write fails (nothing written is lost:
/// the folder stays resumable). On a signal (stop_on_signal) the trials in progress finish, the
/// summary of the complete ones is written, and stopped_by_signal says which signal it was.
BatchResult run_batch(const TrialContext& context, const BatchOptions& options);

/// `binpick merge`: checks that the folders are the M shards of one batch (same manifest
/// identity, each shard once, each complete with every index once and every line whole) and writes
/// out/{run.json, trials.jsonl, summary.json, timings.jsonl, timing_summary.json}; trials.jsonl
/// and summary.json are byte-identical to a single process's run of the whole batch. Throws
/// InputError naming the folder or file (and line) otherwise; nothing is written then.
BatchResult merge_shards(const std::vector<std::filesystem::path>& shard_dirs, const std::filesystem::path& out_dir);

/// A human-readable table of a summary, for stdout; with a timing summary's keys merged in
/// (median_ms, trials_per_hour, jobs) it shows those too.
std::string format_summary(const Json& summary);

}  // namespace binpick::app
