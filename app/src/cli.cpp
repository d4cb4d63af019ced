#include "binpick/app/cli.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/scene.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <string>

namespace binpick::app {

int run_cli(int argc, char** argv) {
  CLI::App cli{"binpick: a headless, physics-based bin-picking simulator (Hough-space recognition coupled with path planning)"};
  cli.set_version_flag("--version", std::string("binpick ") + BINPICK_VERSION);
  cli.require_subcommand(1);

  std::string scene_path;
  auto* validate = cli.add_subcommand("validate", "Load and check a scene and every file it refers to");
  validate->add_option("scene", scene_path, "scene YAML file")->required();

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (validate->parsed()) {
      const Scene scene = load_scene(scene_path);
      std::printf("%s: ok (%d objects of %zu models)\n", scene_path.c_str(), scene.object_count(), scene.objects.size());
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "binpick: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "binpick: runtime failure: %s\n", e.what());
    return 1;
  }
}

}  // namespace binpick::app
