#include "binpick/app/commands.hpp"
#include "binpick/core/error.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <string>

namespace binpick::app {
namespace {

const std::string kTiny = std::string(BINPICK_TEST_DATA) + "/scenes/tiny.yaml";

std::string error_of(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    (void)load_scene_with_overrides(path, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SceneOverrides, SetNestedKeysListEntriesAndNewKeys) {
  const Scene s =
      load_scene_with_overrides(kTiny, {"recognition.low_threshold=3", "objects[0].count=7", "planning.possible_inflation=0.005",
                                        "bin.inner_size=[0.6, 0.5, 0.25]", "sensor.preset=light-section", "loop.max_shakes=4"});
  EXPECT_EQ(s.recognition.low_threshold, 3);
  EXPECT_EQ(s.objects[0].count, 7);
  EXPECT_DOUBLE_EQ(s.planning.possible_inflation, 0.005);
  EXPECT_DOUBLE_EQ(s.bin.inner_size.x(), 0.6);
  EXPECT_EQ(s.sensor.preset, SensorPreset::kLightSection);
  EXPECT_EQ(s.loop.max_shakes, 4);
  // Untouched keys and relative paths (the model) stay those of the file.
  EXPECT_EQ(s.name, "tiny");
  EXPECT_EQ(s.loop.max_attempts, 8);
  EXPECT_EQ(s.objects[0].model.filename(), "casting.yaml");
  EXPECT_EQ(s.source, kTiny);
}

TEST(SceneOverrides, TheEmbeddedDefaultSceneToo) {
  const Scene s = load_scene_with_overrides("", {"objects[0].count=8"});
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.objects[0].count, 8);
  EXPECT_EQ(load_scene_with_overrides("", {}).objects[0].count, 20);
}

TEST(SceneOverrides, BadOverridesNameThemselves) {
  EXPECT_EQ(error_of(kTiny, {"loop.max_shakes"}),
            "--set 'loop.max_shakes': expected KEY=VALUE (e.g. recognition.low_threshold=3)");
  EXPECT_EQ(error_of(kTiny, {"loop..x=1"}),
            "--set 'loop..x=1': expected a key such as planning.box_inflation or objects[0].count");
  EXPECT_EQ(error_of(kTiny, {"objects[3].count=1"}), "--set 'objects[3].count=1': 'objects' is not a list with an entry 3");
  EXPECT_EQ(error_of(kTiny, {"name.x=1"}), "--set 'name.x=1': 'name' is not a mapping");
  EXPECT_EQ(error_of(kTiny, {"planning.arm=[1,"}).rfind("--set 'planning.arm=[1,': the value is not valid YAML (", 0), 0u);
  // What the scene's own validation finds is reported with the overrides, not a line number.
  EXPECT_EQ(error_of(kTiny, {"planning.possible_inflatio=0.01"}),
            kTiny +
                " with --set planning.possible_inflatio=0.01: key 'planning.possible_inflatio': unknown key (expected one of: "
                "condition, arm, robot, robot_base, gripper, approach_height, lift_height, sample_step, box_inflation, "
                "possible_inflation, approach_rotations, approach_rotation_step)");
  EXPECT_EQ(
      error_of(kTiny, {"planning.possible_inflation=0.5"}),
      kTiny + " with --set planning.possible_inflation=0.5: key 'planning.possible_inflation': value 0.5 out of range [0, 0.1]");
}

}  // namespace
}  // namespace binpick::app
