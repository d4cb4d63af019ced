#include "binpick/app/batch.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace binpick::app {
namespace {

/// Reads the complete lines of a JSONL file; a torn last line (interrupted write) is dropped and
/// the file truncated to the last complete line.
std::vector<Json> read_complete_lines(const std::filesystem::path& path) {
  std::vector<Json> lines;
  std::ifstream is(path, std::ios::binary);
  if (!is) return lines;
  std::string line;
  std::uintmax_t good_bytes = 0, pos = 0;
  while (std::getline(is, line)) {
    const bool complete = !is.eof();
    pos += line.size() + 1;
    if (!complete) break;
    try {
      lines.push_back(Json::parse(line));
      good_bytes = pos;
    } catch (const Json::parse_error&) {
      break;
    }
  }
  is.close();
  std::filesystem::resize_file(path, good_bytes);
  return lines;
}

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

}  // namespace

Json run_batch(const TrialContext& context, const BatchOptions& options) {
  require_input(options.trials >= 1, "--trials: expected at least 1 trial, got " + std::to_string(options.trials));
  require_input(options.jobs >= 1 && options.jobs <= 256, "--jobs: expected 1..256, got " + std::to_string(options.jobs));
  std::filesystem::create_directories(options.out_dir);
  const auto meta_path = options.out_dir / "run.json";
  const auto jsonl_path = options.out_dir / "trials.jsonl";
  const auto timings_path = options.out_dir / "timings.jsonl";
  const Condition condition = options.condition.value_or(context.scene.planning.condition);
  Json meta{{"scene", context.scene.source.empty() ? std::string("(embedded default)") : context.scene.source.string()},
            {"scene_name", context.scene.name},
            {"seed", options.seed},
            {"condition", to_string(condition)}};

  std::vector<Json> records, timings;
  if (options.resume && std::filesystem::exists(meta_path)) {
    const Json old = Json::parse(read_text_file(meta_path));
    for (const char* key : {"scene", "seed", "condition"})
      require_input(old[key] == meta[key], meta_path.string() + ": --resume found a run with another " + key + " (" +
                                               old[key].dump() + ", now " + meta[key].dump() + ")");
    records = read_complete_lines(jsonl_path);
    for (std::size_t i = 0; i < records.size(); ++i)
      require_input(records[i]["trial"].get<std::size_t>() == i,
                    jsonl_path.string() + ": trials out of order at line " + std::to_string(i + 1));
    if (records.size() > static_cast<std::size_t>(options.trials)) records.resize(options.trials);
    timings = read_complete_lines(timings_path);
    spdlog::info("resuming: {} of {} trials already done", records.size(), options.trials);
  } else {
    std::filesystem::remove(jsonl_path);
    std::filesystem::remove(timings_path);
  }
  meta["trials"] = options.trials;
  write_atomically(meta_path, [&](std::ostream& os) { os << meta.dump(2) << '\n'; });

  std::ofstream jsonl(jsonl_path, std::ios::app | std::ios::binary);
  std::ofstream timing_file(timings_path, std::ios::app | std::ios::binary);
  require_input(static_cast<bool>(jsonl) && static_cast<bool>(timing_file), jsonl_path.string() + ": cannot write");

  const int first = static_cast<int>(records.size());
  std::atomic<int> next{first};
  std::mutex mutex;
  std::map<int, TrialOutput> ready;  // finished but not yet written (waiting for earlier trials)
  int written = first;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  TrialOptions trial_options;
  trial_options.condition = condition;

  auto worker = [&]() {
    for (int i = next++; i < options.trials; i = next++) {
      TrialOutput out;
      try {
        out = run_trial(context, options.seed, static_cast<std::uint64_t>(i), trial_options);
      } catch (const std::exception& e) {
        // A failing trial is recorded as such and the batch goes on.
        out.record = Json{{"trial", i}, {"seed", options.seed}, {"status", "error"}, {"error", e.what()}};
        out.timings = Json{{"trial", i}};
      }
      std::lock_guard<std::mutex> lock(mutex);
      ready.emplace(i, std::move(out));
      while (!ready.empty() && ready.begin()->first == written) {
        auto& o = ready.begin()->second;
        jsonl << o.record.dump() << '\n';
        jsonl.flush();
        timing_file << o.timings.dump() << '\n';
        timing_file.flush();
        records.push_back(std::move(o.record));
        timings.push_back(std::move(o.timings));
        ready.erase(ready.begin());
        ++written;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const int done_now = written - first;
        const double rate = done_now / std::max(elapsed, 1e-9);
        const double eta = (options.trials - written) / std::max(rate, 1e-9);
        if (tty) {
          const int width = 30, filled = width * written / options.trials;
          std::fprintf(stderr, "\r[%-*s] %d/%d trials  %.1f/min  ETA %s   ", width, std::string(filled, '#').c_str(), written,
                       options.trials, 60 * rate, format_duration(eta).c_str());
          if (written == options.trials) std::fprintf(stderr, "\n");
        } else {
          const auto& r = records.back();
          std::fprintf(stderr, "trial %d/%d: %s\n", written, options.trials,
                       r.value("status", "") == "ok"
                           ? (std::to_string(r["successes"].get<int>()) + "/" + std::to_string(r["attempts"].get<int>()) +
                              " picks, " + r["stop"].get<std::string>())
                                 .c_str()
                           : ("error: " + r.value("error", std::string("?"))).c_str());
        }
      }
    }
  };
  std::vector<std::thread> threads;
  const int jobs = std::min(options.jobs, std::max(1, options.trials - first));
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();

  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Json summary = summarize(records, timings);
  summary["seed"] = options.seed;
  summary["condition"] = to_string(condition);
  summary["jobs"] = options.jobs;
  if (written > first) summary["trials_per_hour"] = 3600.0 * (written - first) / std::max(elapsed, 1e-9);
  write_atomically(options.out_dir / "summary.json", [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  return summary;
}

}  // namespace binpick::app
