#include "batch_files.hpp"
#include "binpick/app/batch.hpp"
#include "binpick/app/bop.hpp"
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace binpick::app {
namespace {

// The one piece of process-wide state: a signal handler can only talk through a lock-free atomic.
// Written by the handler alone; the batch's workers read it.
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void record_stop_signal(int signal) { g_stop_signal.store(signal); }

/// Installs the SIGINT/SIGTERM handlers for the lifetime of a batch and restores the previous ones.
/// SA_RESETHAND: a second signal takes its default action (the user insists; the log keeps its
/// complete lines and resumes).
class StopOnSignal {
 public:
  explicit StopOnSignal(bool enabled) : enabled_(enabled) {
    g_stop_signal.store(0);
    if (!enabled_) return;
    struct sigaction action {};
    action.sa_handler = record_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopOnSignal() {
    if (!enabled_) return;
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  bool enabled_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

std::string format_duration(double seconds) {
  char buf[32];
  if (seconds >= 3600)
    std::snprintf(buf, sizeof(buf), "%dh%02dm", static_cast<int>(seconds / 3600), static_cast<int>(seconds / 60) % 60);
  else if (seconds >= 60)
    std::snprintf(buf, sizeof(buf), "%dm%02ds", static_cast<int>(seconds / 60), static_cast<int>(seconds) % 60);
  else
    std::snprintf(buf, sizeof(buf), "%.0fs", seconds);
  return buf;
}

// Invalid UTF-8 (a model name, an error message) is replaced rather than thrown on: a record is
// always written.
std::string to_line(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

/// The records already in a folder being resumed: checked against the shard's indices, a torn last
/// line cut off. Timings are cut to the trials kept.
void load_for_resume(const std::filesystem::path& jsonl_path, const std::filesystem::path& timings_path, const Manifest& manifest,
                     std::vector<Json>& records, std::vector<Json>& timings) {
  const JsonlFile trials = read_jsonl(jsonl_path, /*keep_lines=*/false, summary_record);
  const long long count = manifest.shard.size(manifest.trials);
  require_input(static_cast<long long>(trials.records.size()) <= count,
                jsonl_path.string() + ": " + std::to_string(trials.records.size()) + " trials, more than the " +
                    std::to_string(count) + " of this batch's shard");
  for (std::size_t j = 0; j < trials.records.size(); ++j) {
    const Json& r = trials.records[j];
    const long long want = manifest.shard.trial_at(static_cast<long long>(j));
    require_input(r.is_object() && r.contains("trial") && r["trial"].is_number_unsigned() && r["trial"].get<long long>() == want,
                  jsonl_path.string() + ":" + std::to_string(j + 1) + ": expected trial " + std::to_string(want) +
                      " (damaged file; start again without --resume)");
  }
  if (trials.torn) std::filesystem::resize_file(jsonl_path, trials.complete_bytes);
  records = trials.records;

  // Keep the timing lines of the kept trials, in order; anything else (a torn line, a timing
  // written before its trial line was) is dropped and the file rewritten without it.
  const JsonlFile t = read_jsonl(timings_path);
  std::size_t keep = 0;
  while (keep < t.records.size() && keep < records.size() && t.records[keep].is_object() &&
         t.records[keep].value("trial", -1LL) == records[keep]["trial"].get<long long>())
    ++keep;
  timings.assign(t.records.begin(), t.records.begin() + static_cast<long>(keep));
  if (keep != t.records.size() || t.torn)
    write_atomically(timings_path, [&](std::ostream& os) {
      for (std::size_t j = 0; j < keep; ++j) os << t.lines[j] << '\n';
    });
}

}  // namespace

BatchResult run_batch(const TrialContext& context, const BatchOptions& options) {
  require_input(options.trials >= 1, "--trials: expected at least 1 trial, got " + std::to_string(options.trials));
  require_input(options.jobs >= 1 && options.jobs <= 256, "--jobs: expected 1..256, got " + std::to_string(options.jobs));
  require_input(options.shard.index >= 1 && options.shard.index <= options.shard.count,
                "--shard: expected K/M with 1 <= K <= M, got " + std::to_string(options.shard.index) + "/" +
                    std::to_string(options.shard.count));
  const auto meta_path = options.out_dir / "run.json";
  const auto jsonl_path = options.out_dir / "trials.jsonl";
  const auto timings_path = options.out_dir / "timings.jsonl";
  const Condition condition = options.condition.value_or(context.scene.planning.condition);
  const ExecutionMode mode = options.mode.value_or(context.scene.execution.mode);

  Manifest manifest;
  manifest.scene = context.scene.source.empty() ? std::string("(embedded default)") : context.scene.source.string();
  manifest.scene_name = context.scene.name;
  manifest.scene_files = scene_files(context, options.scene_yaml);
  manifest.scene_hash = scene_hash(manifest.scene_files);
  manifest.seed = options.seed;
  manifest.condition = to_string(condition);
  manifest.trials = options.trials;
  manifest.shard = options.shard;
  manifest.mode = to_string(mode);
  const long long shard_trials = manifest.shard.size(manifest.trials);

  std::vector<Json> records, timings;
  if (options.resume) {
    require_input(
        std::filesystem::exists(meta_path),
        meta_path.string() + ": --resume needs the folder of an earlier run (no run.json here); start without --resume");
    const Manifest old = read_manifest(meta_path);
    const std::string diff = manifest_difference(old, manifest, true);
    require_input(diff.empty(), meta_path.string() + ": --resume of another batch: " + diff +
                                    " (resume with the settings of the run in this folder, or use a new --out)");
    load_for_resume(jsonl_path, timings_path, manifest, records, timings);
    spdlog::info("resuming: {} of {} trials already done", records.size(), shard_trials);
  } else {
    std::filesystem::create_directories(options.out_dir);
    // The old logs go before the new manifest is written, so a folder never pairs one with the other.
    for (const char* name : {"trials.jsonl", "timings.jsonl", "summary.json", "timing_summary.json"})
      std::filesystem::remove(options.out_dir / name);
  }
  if (!options.bop_dir.empty()) {
    const auto& bop = options.bop_dir;
    if (!options.resume) {
      require_input(!std::filesystem::exists(bop) || (std::filesystem::is_directory(bop) && std::filesystem::is_empty(bop)),
                    "--bop " + bop.string() + ": expected a new or empty folder (a batch does not mix with other scenes)");
    } else {
      for (const Json& r : records) {
        if (r.value("status", "") != "ok") continue;  // a trial that failed has no scene
        const auto dir = bop::scene_dir(bop, r["trial"].get<long long>());
        require_input(std::filesystem::is_directory(dir), "--bop " + bop.string() + ": --resume: " + dir.string() +
                                                              " is missing (a trial done without --bop, or another folder)");
      }
    }
    bop::write_dataset_files(bop, context.scene.camera.intrinsics, context.models);
  }
  write_atomically(meta_path, [&](std::ostream& os) { os << manifest_to_json(manifest).dump(2) << '\n'; });

  LineAppender jsonl(jsonl_path), timing_file(timings_path);
  StopOnSignal stop_on_signal(options.stop_on_signal);

  const long long first = static_cast<long long>(records.size());
  std::atomic<long long> next{first};
  std::mutex mutex;
  std::map<long long, TrialOutput> ready;  // finished but not yet written (waiting for earlier trials)
  long long written = first;
  std::exception_ptr write_failure;  // the first failed write stops every worker
  std::atomic<bool> failed{false};
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  TrialOptions trial_options;
  trial_options.condition = condition;
  trial_options.mode = mode;
  trial_options.bop_dir = options.bop_dir;

  auto write_ready = [&]() {  // under the mutex
    while (!ready.empty() && ready.begin()->first == written) {
      auto& o = ready.begin()->second;
      const std::string line = to_line(o.record);
      jsonl.append(line);
      timing_file.append(to_line(o.timings));
      // Kept as read back from the line, so this summary is the one resume and merge compute.
      records.push_back(summary_record(Json::parse(line)));
      timings.push_back(std::move(o.timings));
      ready.erase(ready.begin());
      ++written;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = static_cast<double>(written - first) / std::max(elapsed, 1e-9);
      const double eta = static_cast<double>(shard_trials - written) / std::max(rate, 1e-9);
      if (tty) {
        const int width = 30, filled = static_cast<int>(width * written / shard_trials);
        std::fprintf(stderr, "\r[%-*s] %lld/%lld trials  %.1f/min  ETA %s   ", width, std::string(filled, '#').c_str(), written,
                     shard_trials, 60 * rate, format_duration(eta).c_str());
        if (written == shard_trials) std::fprintf(stderr, "\n");
      } else {
        const auto& r = records.back();
        std::fprintf(stderr, "trial %lld/%lld: %s\n", written, shard_trials,
                     r.value("status", "") == "ok"
                         ? (std::to_string(r["successes"].get<int>()) + "/" + std::to_string(r["attempts"].get<int>()) +
                            " picks, " + r["stop"].get<std::string>())
                               .c_str()
                         : ("error: " + r.value("error", std::string("?"))).c_str());
      }
    }
  };
  auto worker = [&]() {
    // Built on this thread at its first trial and kept for the rest (one GL context per worker).
    std::unique_ptr<TrialWorkspace> workspace;
    while (!failed.load() && g_stop_signal.load() == 0) {
      const long long j = next++;
      if (j >= shard_trials) break;
      const long long i = manifest.shard.trial_at(j);
      TrialOutput out;
      try {
        if (workspace == nullptr) workspace = std::make_unique<TrialWorkspace>(context);
        out = run_trial(context, options.seed, static_cast<std::uint64_t>(i), trial_options, workspace.get());
      } catch (const bop::WriteError&) {
        // A failed export write stops the batch like a failed log write: the trial is not logged,
        // so --resume runs it (and its scene) again.
        std::lock_guard<std::mutex> lock(mutex);
        if (!write_failure) write_failure = std::current_exception();
        failed.store(true);
        break;
      } catch (const std::exception& e) {
        // A failing trial is recorded as such and the batch goes on.
        out.record = Json{{"trial", i}, {"seed", options.seed}, {"status", "error"}, {"error", e.what()}};
        out.timings = Json{{"trial", i}};
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (failed.load()) break;
      ready.emplace(j, std::move(out));
      try {
        write_ready();
      } catch (...) {
        write_failure = std::current_exception();
        failed.store(true);
      }
    }
  };
  std::vector<std::thread> threads;
  const long long jobs = std::min<long long>(options.jobs, std::max<long long>(1, shard_trials - first));
  for (long long j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (write_failure) std::rethrow_exception(write_failure);
  jsonl.close();
  timing_file.close();

  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  BatchResult result;
  result.stopped_by_signal = written < shard_trials ? g_stop_signal.load() : 0;
  result.summary = batch_summary(records, manifest);
  if (result.stopped_by_signal != 0) result.summary["interrupted"] = true;
  result.timing_summary =
      Json{{"timed_trials", timings.size()}, {"median_ms", summarize_timings(timings)}, {"jobs", options.jobs}};
  if (written > first)
    result.timing_summary["trials_per_hour"] = 3600.0 * static_cast<double>(written - first) / std::max(elapsed, 1e-9);
  write_summaries(options.out_dir, result);
  return result;
}

}  // namespace binpick::app
