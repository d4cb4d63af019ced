// Reading a trials folder's JSONL logs (complete lines only) and the summary files every batch
// writes, shared by run_batch (sim_batch.cpp) and merge_shards (batch_files.cpp).
#pragma once

#include "binpick/app/batch.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace binpick::app {

/// A JSONL file's complete lines (each ends with a newline and parses), their records, and how
/// the file ends: `torn` when its last line has no newline (a write cut short by a kill).
struct JsonlFile {
  std::vector<std::string> lines;  ///< without the newline (unless not kept)
  std::vector<Json> records;
  std::uintmax_t complete_bytes = 0;  ///< bytes up to the end of the last complete line
  bool torn = false;
};

/// Reads `path` (missing = empty). A complete line that is not JSON is an InputError naming the
/// file and line; a torn last line is reported in `torn`, not read. `keep_lines` false leaves
/// `lines` empty and `reduce` (when given) maps each record as it is read, so a large log is never
/// in memory whole.
JsonlFile read_jsonl(const std::filesystem::path& path, bool keep_lines = true, Json (*reduce)(const Json&) = nullptr);

/// What a batch keeps of a trial record in memory for its summary: the top-level keys, and of
/// each pick its scalar fields (outcome, hit, ...), without the per-frame recognition, evaluation
/// and rejection details that make a default-scene record ~0.6 MB. summarize() gives the same on
/// these as on the full records (tested), so batches of any size fit in memory.
Json summary_record(const Json& record);

/// Writes summary.json and timing_summary.json into `dir` (each through a temporary file).
void write_summaries(const std::filesystem::path& dir, const BatchResult& result);

}  // namespace binpick::app
