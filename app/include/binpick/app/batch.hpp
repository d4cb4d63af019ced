// Seeded Monte-Carlo batches (`binpick trials`, `binpick gate`): trial i uses (seed, i) only, so
// results do not depend on the number of jobs or the order of completion. Results stream to
// trials.jsonl in trial order; an interrupted batch resumes without losing or duplicating a trial.
#pragma once

#include "binpick/app/stats.hpp"
#include "binpick/app/trial.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick::app {

struct BatchOptions {
  int trials = 10;
  std::uint64_t seed = 1;
  int jobs = 1;
  std::optional<Condition> condition;
  std::filesystem::path out_dir = "binpick-trials";
  bool resume = false;
};

/// Aggregates trial records (and optional timing records) into the summary: pick success rate
/// and bin clearance with Wilson 95 % intervals, collisions per pick by what was hit, failure
/// modes, median time per stage.
Json summarize(const std::vector<Json>& records, const std::vector<Json>& timings);

/// Runs (or resumes) a batch; writes out_dir/{run.json, trials.jsonl, timings.jsonl, summary.json}
/// and returns the summary. Throws InputError when --resume finds a run with other settings.
Json run_batch(const TrialContext& context, const BatchOptions& options);

/// A human-readable table of a summary, for stdout.
std::string format_summary(const Json& summary);

}  // namespace binpick::app
