// Writes the project's own object models (block, casting): meshes, convex parts, model files.
// Usage: binpick_generate_models [MODELS_DIR]   (default: the models/ folder of the source tree)
#include "binpick/core/error.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/source_paths.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

int main(int argc, char** argv) {
  const std::filesystem::path out =
      argc > 1 ? std::filesystem::path(argv[1]) : std::filesystem::path(BINPICK_SOURCE_DIR) / "models";
  try {
    binpick::generate_project_models(out);
  } catch (const binpick::InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  spdlog::info("wrote block and casting into {}", out.string());
  return 0;
}
