#include "binpick/app/trial.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/source_paths.hpp"

#ifdef BINPICK_WITH_SIM
#include "binpick/sim/physics_model.hpp"
#endif

#include <filesystem>

namespace binpick::app {

TrialContext load_context(const Scene& scene) {
  TrialContext context;
  context.scene = scene;
  for (const auto& spec : scene.objects) context.models.push_back(load_model(spec.model));
  context.recognition_models = recognition::compile(context.models, scene.recognition);
#ifdef BINPICK_WITH_SIM
  context.physics = sim::compile_physics(scene, context.models);
#endif
  if (scene.planning.arm) {
    if (scene.planning.robot_urdf.empty()) {
      context.robot = planning::load_project_arm(BINPICK_SOURCE_DIR);
    } else {
      context.robot = planning::load_robot_urdf(scene.planning.robot_urdf);
    }
    context.robot->X_FG = planning::flange_to_gripper(scene.planning.gripper);
  }
  return context;
}

}  // namespace binpick::app
