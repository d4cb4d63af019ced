#include "batch_files.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"

#include <fstream>
#include <map>
#include <unordered_map>

namespace binpick::app {

JsonlFile read_jsonl(const std::filesystem::path& path, bool keep_lines, Json (*reduce)(const Json&)) {
  JsonlFile file;
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    require_input(!std::filesystem::exists(path), path.string() + ": not readable");
    return file;
  }
  std::string line;
  while (std::getline(is, line)) {
    if (is.eof()) {  // no newline after it: torn
      file.torn = true;
      break;
    }
    try {
      Json record = Json::parse(line);
      file.records.push_back(reduce ? reduce(record) : std::move(record));
    } catch (const Json::parse_error&) {
      throw InputError(path.string() + ":" + std::to_string(file.records.size() + 1) + ": not a JSON record (damaged file)");
    }
    file.complete_bytes += line.size() + 1;
    if (keep_lines) file.lines.push_back(std::move(line));
  }
  require_input(!is.bad(), path.string() + ": read error");
  return file;
}

Json summary_record(const Json& record) {
  if (!record.is_object() || !record.contains("picks") || !record["picks"].is_array()) return record;
  Json kept = Json::object();
  for (const auto& [key, value] : record.items()) {
    if (key != "picks") {
      kept[key] = value;
      continue;
    }
    Json picks = Json::array();
    for (const auto& pick : value) {
      Json p = Json::object();
      if (pick.is_object())
        for (const auto& [k, v] : pick.items()) {
          if (!v.is_structured()) p[k] = v;
          // summarize() counts the parts a pick disturbed; it needs no ids.
          if (k == "disturbed" && v.is_array()) p[k] = v.size();
        }
      picks.push_back(std::move(p));
    }
    kept["picks"] = std::move(picks);
  }
  return kept;
}

Json batch_summary(const std::vector<Json>& records, const Manifest& manifest) {
  Json s = summarize(records, {});
  s["seed"] = manifest.seed;
  s["condition"] = manifest.condition;
  s["mode"] = manifest.mode;
  if (manifest.shard.count > 1)
    s["shard"] = Json{{"index", manifest.shard.index}, {"count", manifest.shard.count}, {"of_trials", manifest.trials}};
  return s;
}

void write_summaries(const std::filesystem::path& dir, const BatchResult& result) {
  write_atomically(dir / "summary.json", [&](std::ostream& os) { os << result.summary.dump(2) << '\n'; });
  write_atomically(dir / "timing_summary.json", [&](std::ostream& os) { os << result.timing_summary.dump(2) << '\n'; });
}

BatchResult merge_shards(const std::vector<std::filesystem::path>& shard_dirs, const std::filesystem::path& out_dir) {
  require_input(!shard_dirs.empty(), "merge: expected at least one shard folder");
  struct Loaded {
    std::filesystem::path dir;
    Manifest manifest;
  };
  std::vector<Loaded> shards;
  std::map<int, std::size_t> by_index;  // shard K -> position in `shards`
  std::error_code ec;
  const auto out_canonical = std::filesystem::weakly_canonical(out_dir, ec);
  for (const auto& dir : shard_dirs) {
    require_input(std::filesystem::is_directory(dir), dir.string() + ": not a folder (expected a shard's --out folder)");
    require_input(ec || std::filesystem::weakly_canonical(dir) != out_canonical,
                  out_dir.string() + ": --out is one of the shard folders (merge writes into a folder of its own)");
    Loaded s{dir, read_manifest(dir / "run.json")};
    const std::string run_json = (dir / "run.json").string();
    if (!shards.empty()) {
      const std::string diff = manifest_difference(s.manifest, shards.front().manifest, false);
      require_input(diff.empty(),
                    run_json + ": a shard of another batch than " + shards.front().dir.string() + " (" + diff + ")");
    }
    require_input(s.manifest.binpick_version == BINPICK_VERSION, run_json + ": written by binpick " + s.manifest.binpick_version +
                                                                     ", this is binpick " BINPICK_VERSION
                                                                     " (merge with the binary that ran the shards)");
    const auto [it, fresh] = by_index.emplace(s.manifest.shard.index, shards.size());
    if (!fresh)
      throw InputError(run_json + ": shard " + std::to_string(s.manifest.shard.index) + "/" +
                       std::to_string(s.manifest.shard.count) + " given twice (also " + shards[it->second].dir.string() + ")");
    shards.push_back(std::move(s));
  }
  const Manifest& batch = shards.front().manifest;
  for (int k = 1; k <= batch.shard.count; ++k) {
    if (by_index.count(k)) continue;
    std::string given;
    for (const auto& [index, pos] : by_index) given += (given.empty() ? "" : ", ") + std::to_string(index);
    throw InputError("merge: shard " + std::to_string(k) + "/" + std::to_string(batch.shard.count) + " missing (given: " + given +
                     "; the batch of " + shards.front().dir.string() + " has " + std::to_string(batch.shard.count) + " shards)");
  }

  // Every shard complete: its lines whole, the trial indices exactly its own, in order. Read one
  // line at a time (10 000 default-scene trials are ~6 GB): the summary keeps summary_record()s.
  std::vector<Json> records(static_cast<std::size_t>(batch.trials));
  for (auto& s : shards) {
    const auto path = s.dir / "trials.jsonl";
    const Shard& shard = s.manifest.shard;
    const long long expected = shard.size(batch.trials);
    const std::string name = std::to_string(shard.index) + "/" + std::to_string(shard.count);
    std::unordered_map<long long, std::size_t> line_of;
    std::ifstream is(path, std::ios::binary);
    require_input(static_cast<bool>(is) || !std::filesystem::exists(path), path.string() + ": not readable");
    std::string line;
    std::size_t j = 0;
    for (; std::getline(is, line); ++j) {
      const std::string where = path.string() + ":" + std::to_string(j + 1) + ": ";
      require_input(!is.eof(), where + "truncated line (the shard was interrupted: run it again with --resume, then merge)");
      Json r;
      try {
        r = Json::parse(line);
      } catch (const Json::parse_error&) {
        throw InputError(where + "not a JSON record (damaged file)");
      }
      require_input(r.is_object() && r.contains("trial") && r["trial"].is_number_unsigned() && r.contains("seed") &&
                        r["seed"].is_number_unsigned(),
                    where + "not a trial record (expected keys 'trial' and 'seed')");
      const long long trial = r["trial"].get<long long>();
      require_input(r["seed"].get<std::uint64_t>() == batch.seed,
                    where + "trial of seed " + std::to_string(r["seed"].get<std::uint64_t>()) + ", the batch has seed " +
                        std::to_string(batch.seed));
      const auto [seen, fresh] = line_of.emplace(trial, j + 1);
      if (!fresh)
        throw InputError(where + "trial " + std::to_string(trial) + " appears twice (also line " + std::to_string(seen->second) +
                         ")");
      const long long want = shard.trial_at(static_cast<long long>(j));
      require_input(static_cast<long long>(j) < expected && trial == want,
                    where + "trial " + std::to_string(trial) + " does not belong here (shard " + name + " line " +
                        std::to_string(j + 1) + " is trial " + std::to_string(want) + ")");
      records[static_cast<std::size_t>(trial)] = summary_record(r);
    }
    require_input(!is.bad(), path.string() + ": read error");
    require_input(static_cast<long long>(j) == expected,
                  path.string() + ": " + std::to_string(j) + " of shard " + name + "'s " + std::to_string(expected) +
                      " trials (incomplete: run it again with --resume, then merge)");
  }

  // Interleave: trial i is line i / M of shard i mod M + 1 (the files were checked above).
  std::vector<std::ifstream> inputs;
  inputs.reserve(static_cast<std::size_t>(batch.shard.count));
  for (int k = 1; k <= batch.shard.count; ++k)
    inputs.emplace_back(shards[by_index.at(k)].dir / "trials.jsonl", std::ios::binary);
  std::filesystem::create_directories(out_dir);
  write_atomically(out_dir / "trials.jsonl", [&](std::ostream& os) {
    std::string line;
    for (long long i = 0; i < batch.trials; ++i) {
      auto& in = inputs[static_cast<std::size_t>(i % batch.shard.count)];
      if (!std::getline(in, line)) throw std::runtime_error("merge: a shard's trials.jsonl changed while merging");
      os << line << '\n';
    }
  });

  // Timings are wall-clock and secondary: each shard's complete lines, in trial order, where present.
  std::map<long long, std::string> timing_lines;
  std::vector<Json> timings;
  for (const auto& s : shards) {
    const JsonlFile t = read_jsonl(s.dir / "timings.jsonl");
    for (std::size_t k = 0; k < t.records.size(); ++k)
      if (t.records[k].is_object() && t.records[k].contains("trial") && t.records[k]["trial"].is_number_unsigned())
        timing_lines.emplace(t.records[k]["trial"].get<long long>(), t.lines[k]);
  }
  write_atomically(out_dir / "timings.jsonl", [&](std::ostream& os) {
    for (const auto& [trial, line] : timing_lines) {
      if (trial >= batch.trials) continue;
      os << line << '\n';
      timings.push_back(Json::parse(line));
    }
  });

  Manifest merged = batch;
  merged.shard = Shard{};
  BatchResult result;
  result.summary = batch_summary(records, merged);
  result.timing_summary = Json{{"timed_trials", timings.size()}, {"median_ms", summarize_timings(timings)}};
  write_summaries(out_dir, result);
  write_atomically(out_dir / "run.json", [&](std::ostream& os) { os << manifest_to_json(merged).dump(2) << '\n'; });
  return result;
}

}  // namespace binpick::app
