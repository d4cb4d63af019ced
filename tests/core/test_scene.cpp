// Scene loading: a good file parses to the expected values; each malformed file gives its exact
// one-line message naming the file, the line and the key.
#include "binpick/core/error.hpp"
#include "binpick/core/scene.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <string>

namespace binpick {
namespace {

const std::string kDir = std::string(BINPICK_TEST_DATA) + "/scenes/";

TEST(SceneTest, GoodFileParses) {
  const Scene s = load_scene(kDir + "good.yaml");
  EXPECT_EQ(s.name, "good");
  EXPECT_EQ(s.seed, 7u);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].count, 3);
  EXPECT_EQ(s.camera.intrinsics.width, 320);
  EXPECT_DOUBLE_EQ(s.camera.intrinsics.cx, 159.5);  // image centre by default
  EXPECT_FALSE(s.sensor.shadow);                    // ideal preset ...
  EXPECT_TRUE(s.sensor.axial_noise);                // ... with one effect switched back on
  EXPECT_EQ(s.drop.layout, LayoutKind::kExplicit);
  ASSERT_EQ(s.drop.placed.size(), 1u);
  EXPECT_NEAR(s.drop.placed[0].X_WO.translation().z(), 0.05, 1e-12);
  EXPECT_EQ(s.object_count(), 1);
  EXPECT_EQ(s.recognition.high_threshold, 6);
  EXPECT_EQ(s.planning.condition, Condition::kDetected);
  EXPECT_FALSE(s.planning.arm);
  EXPECT_EQ(s.loop.max_attempts, 5);
  const Camera camera = s.make_camera();
  // Looking down: the optical axis is world -z.
  EXPECT_NEAR((camera.X_WC.linear() * Eigen::Vector3d::UnitZ()).z(), -1.0, 1e-12);
}

TEST(SceneTest, RecognitionStageParametersParse) {
  const Scene s = parse_scene(
      "objects:\n  - model: model_stub.yaml\nrecognition:\n  verification:\n    inlier_tolerance: 0.003\n"
      "  low_peaks:\n    min_votes: 4\n  single_face:\n    enabled: false\n  search:\n    line_step: 0.004\n",
      kDir + "inline.yaml");
  EXPECT_DOUBLE_EQ(s.recognition.verification.inlier_tolerance, 0.003);
  EXPECT_DOUBLE_EQ(s.recognition.verification.see_through_margin, VerifyParams{}.see_through_margin);
  EXPECT_EQ(s.recognition.low_peaks.min_votes, 4);
  EXPECT_FALSE(s.recognition.single_face.enabled);
  EXPECT_DOUBLE_EQ(s.recognition.search.line_step, 0.004);
}

TEST(SceneTest, DefaultsLiveInOnePlace) {
  const Scene s = parse_scene("objects:\n  - model: model_stub.yaml\n", kDir + "inline.yaml");
  EXPECT_EQ(s.recognition.high_threshold, 5);  // the paper's threshold
  EXPECT_EQ(s.planning.condition, Condition::kDetectedPossible);
  EXPECT_EQ(s.sensor.preset, SensorPreset::kLightSection);
  EXPECT_NEAR(s.camera.position_W.z(), 1.0, 1e-12);
  EXPECT_EQ(s.execution.mode, ExecutionMode::kPhysical);
  const Scene k =
      parse_scene("objects:\n  - model: model_stub.yaml\nexecution: {mode: kinematic, lift_speed: 0.2}\n", kDir + "inline.yaml");
  EXPECT_EQ(k.execution.mode, ExecutionMode::kKinematic);
  EXPECT_DOUBLE_EQ(k.execution.lift_speed, 0.2);
}

struct BadScene {
  const char* file;
  const char* message;  // after the directory prefix
};

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, GivesExactMessage) {
  const BadScene& bad = GetParam();
  const std::string path = kDir + "bad/" + bad.file;
  try {
    (void)load_scene(path);
    FAIL() << path << " loaded without error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + bad.message);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, BadSceneTest,
    ::testing::Values(
        BadScene{"unknown_key.yaml", ":3: key 'objects[0].cuont': unknown key (expected one of: model, count)"},
        BadScene{"vec_size.yaml", ":3: key 'bin.inner_size': expected a list of 3 numbers [x, y, z]"},
        BadScene{"zero_count.yaml", ":3: key 'objects[0].count': value 0 out of range [1, 1000]"},
        BadScene{"negative_count.yaml", ":3: key 'objects[0].count': value -4 out of range [1, 1000]"},
        BadScene{"bad_preset.yaml", ":4: key 'sensor.preset': expected one of: ideal, light-section, kinect-like, got 'lidar'"},
        BadScene{"negative_focal.yaml", ":4: key 'camera.fx': value -1000 out of range [1, 1e+06]"},
        BadScene{"nan_pose.yaml", ":7: key 'drop.placed[0].position': expected a list of 3 finite numbers, got '.nan'"},
        BadScene{"wrong_type.yaml", ":4: key 'recognition.high_threshold': expected an integer, got 'five'"},
        BadScene{"low_above_high.yaml", ":5: key 'recognition.low_threshold': must not exceed high_threshold (3)"},
        BadScene{"verification_typo.yaml",
                 ":5: key 'recognition.verification.inlier_tol': unknown key (expected one of: sample_spacing, coarse_spacing, "
                 "inlier_tolerance, see_through_margin, max_see_through, min_samples, min_inlier_fraction, "
                 "min_free_inlier_fraction, min_inliers, through_weight, hidden_weight, max_possible_see_through, "
                 "claim_cell_px, rival_overlap, self_occlusion, view_directions, max_outline_continuation, "
                 "min_outline_cells)"},
        BadScene{"face_fill_range.yaml", ":5: key 'recognition.single_face.min_fill': value 1.5 out of range [0.1, 1]"},
        BadScene{"no_objects.yaml", ":1: key 'objects': missing (expected a list of {model, count})"},
        BadScene{"invalid_yaml.yaml", ":3: invalid YAML: end of map flow not found"},
        BadScene{"bad_condition.yaml",
                 ":4: key 'planning.condition': expected one of: known, detected, detected+possible, got 'everything'"},
        BadScene{"camera_in_bin.yaml", ":4: key 'camera.position': the camera must be above the bin rim (z > 0.2 m)"},
        BadScene{"coarse_samples.yaml", ":4: key 'planning.sample_step': value 0.01 out of range [0.0001, 0.002]"},
        BadScene{"negative_seed.yaml", ":3: key 'seed': expected a non-negative integer, got '-3'"},
        BadScene{"not_a_map.yaml", ": expected a YAML mapping at the top level (name, seed, bin, objects, ...)"},
        BadScene{"negative_shakes.yaml", ":4: key 'loop.max_shakes': value -1 out of range [0, 100000]"},
        BadScene{"negative_finger_reach.yaml", ":4: key 'planning.gripper.finger_reach': value -0.01 out of range [0, 0.2]"},
        BadScene{"bad_execution_mode.yaml", ":4: key 'execution.mode': expected one of: physical, kinematic, got 'dynamic'"},
        BadScene{"zero_grip_force.yaml", ":4: key 'planning.gripper.grip_force': value 0 out of range [0.001, 100000]"},
        BadScene{"explicit_empty.yaml", ":4: key 'drop.placed': layout 'explicit' needs at least one placed object"}),
    [](const ::testing::TestParamInfo<BadScene>& info) {
      std::string name = info.param.file;
      return name.substr(0, name.find('.'));
    });

TEST(SceneTest, MissingModelFileNamesResolvedPath) {
  const std::string path = kDir + "bad/missing_file.yaml";
  try {
    (void)load_scene(path);
    FAIL();
  } catch (const InputError& e) {
    const std::string resolved = (std::filesystem::path(kDir) / "bad/no_such_model.yaml").lexically_normal().string();
    EXPECT_EQ(std::string(e.what()), path + ":2: key 'objects[0].model': file not found: " + resolved);
  }
}

TEST(SceneTest, BinScaleWithoutMeshIsRejected) {
  const std::string path = kDir + "bad/bin_scale_without_mesh.yaml";
  try {
    (void)load_scene(path);
    FAIL() << path << " loaded without error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":3: key 'bin.scale': only valid with bin.mesh (a mesh bin)");
  }
}

TEST(SceneTest, MissingSceneFile) { EXPECT_THROW((void)load_scene(kDir + "nope.yaml"), InputError); }

TEST(SceneTest, PresetsSwitchEffects) {
  const SensorParams ideal = sensor_preset(SensorPreset::kIdeal);
  EXPECT_FALSE(ideal.shadow || ideal.axial_noise || ideal.lateral_noise || ideal.quantization || ideal.edge_holes ||
               ideal.specular || ideal.grazing_dropout);
  const SensorParams kinect = sensor_preset(SensorPreset::kKinectLike);
  EXPECT_TRUE(kinect.nguyen_model);
  EXPECT_TRUE(sensor_preset(SensorPreset::kLightSection).shadow);
}

}  // namespace
}  // namespace binpick
