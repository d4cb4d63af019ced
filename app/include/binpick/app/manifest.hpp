// A batch's manifest (run.json): what identifies the batch a trials folder belongs to (the
// scene's content hash, the binary version, seed, condition, trial count) and which of its trial
// indices the folder holds (shard K of M). --resume and `binpick merge` check folders against it.
#pragma once

#include "binpick/app/trial.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace binpick::app {

/// Shard K of M (1 <= K <= M) holds the trial indices i with i mod M == K - 1, in increasing order:
/// K - 1, K - 1 + M, K - 1 + 2M, ... below N. The assignment depends on K and M only (not on N,
/// the machine or the time), so a resubmitted shard runs exactly the trials it ran before.
struct Shard {
  int index = 1;  ///< K, 1-based
  int count = 1;  ///< M
  /// How many of the N trials this shard holds.
  [[nodiscard]] long long size(long long trials) const;
  /// The trial index of the shard's j-th trial (j from 0).
  [[nodiscard]] long long trial_at(long long j) const { return index - 1 + j * count; }
  friend bool operator==(const Shard&, const Shard&) = default;
};

/// Parses "K/M" (1 <= K <= M <= 100000). Throws InputError naming `--shard` otherwise.
Shard parse_shard(const std::string& text);

/// One file a scene depends on: its role ("scene", "objects[0].model", "objects[0].model.mesh",
/// "planning.robot.mesh[2]", ...), the path it was read from, and the SHA-256 of its bytes.
struct SceneFile {
  std::string role;
  std::string path;
  std::string sha256;
};

/// Every file the scene's trials read: the scene YAML (`scene_yaml` = the bytes it was parsed
/// from; empty = read scene.source), bin.mesh, each model file with its mesh and convex parts, and
/// the robot URDF with its collision meshes. Throws InputError naming a file that cannot be read.
std::vector<SceneFile> scene_files(const TrialContext& context, std::string_view scene_yaml = {});

/// The scene hash: SHA-256 over the roles and content hashes of scene_files() (not their paths,
/// so the same scene checked out elsewhere has the same hash; an edit to any file changes it).
std::string scene_hash(const std::vector<SceneFile>& files);

/// The manifest written to run.json.
struct Manifest {
  std::string binpick_version = BINPICK_VERSION;
  std::string scene;  ///< the scene's path (for people; not compared)
  std::string scene_name;
  std::string scene_hash;
  std::vector<SceneFile> scene_files;
  std::uint64_t seed = 0;
  std::string condition;
  std::string mode = "physical";  ///< execution.mode of every trial
  long long trials = 0;  ///< N, of the whole batch
  Shard shard;
};

Json manifest_to_json(const Manifest& m);
/// Reads run.json; throws InputError naming the file when it is missing, malformed, or lacks a key.
Manifest read_manifest(const std::filesystem::path& run_json);

/// The first key that differs between two manifests' batch identity (binary version, scene hash,
/// seed, condition, execution mode, trials, shard count), as "seed 11 against 12", or empty when they agree.
/// With `with_shard` the shard index counts as well (resume: the same shard again).
std::string manifest_difference(const Manifest& have, const Manifest& want, bool with_shard);

}  // namespace binpick::app
