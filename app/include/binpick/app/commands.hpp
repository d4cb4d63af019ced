// The subcommands behind the CLI, as functions over plain option structs (testable without argv).
#pragma once

#include "binpick/app/batch.hpp"
#include "binpick/core/scene.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick::app {

/// The scene at `path`, or the embedded default scene (20 castings) when `path` is empty.
Scene load_scene_or_default(const std::string& path);

/// `binpick validate`: loads the scene, its models and robot; prints a one-line verdict.
int validate_scene_files(const std::string& scene_path);

struct ModelCommand {
  std::string mesh;
  double scale = 1.0;
  std::string name;
  std::string out;
};
int run_model_command(const ModelCommand& command);

struct RecognizeCommand {
  std::string depth, camera, gt, scene, out;
  std::vector<std::string> models;
};
int run_recognize_command(const RecognizeCommand& command);

struct RenderCommand {
  std::string scene, out;
  std::optional<std::uint64_t> seed;
};
int run_render_command(const RenderCommand& command);

struct RunCommand {
  std::string scene;
  std::string out = "binpick-run";
  std::optional<std::uint64_t> seed;
  std::uint64_t trial = 0;
  std::optional<Condition> condition;
};
int run_run_command(const RunCommand& command);

struct BatchCommand {
  std::string scene;
  std::optional<std::uint64_t> seed;
  BatchOptions options;
  bool gate = false;
  double min_success = 0.0;
};
int run_batch_command(const BatchCommand& command);

}  // namespace binpick::app
