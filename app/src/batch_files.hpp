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
  std::vector<std::string> lines;  ///< without the newline
  std::vector<Json> records;
  std::uintmax_t complete_bytes = 0;  ///< bytes up to the end of the last complete line
  bool torn = false;
};

/// Reads `path` (missing = empty). A complete line that is not JSON is an InputError naming the
/// file and line; a torn last line is reported in `torn`, not read.
JsonlFile read_jsonl(const std::filesystem::path& path);

/// Writes summary.json and timing_summary.json into `dir` (each through a temporary file).
void write_summaries(const std::filesystem::path& dir, const BatchResult& result);

}  // namespace binpick::app
