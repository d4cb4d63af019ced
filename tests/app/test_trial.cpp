// run_trial with a workspace kept across trials (one range finder per worker) gives the records of
// trials that build their own, in any order of trials; a workspace of another context is refused.
#include "binpick/app/commands.hpp"
#include "binpick/app/trial.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace binpick::app {
namespace {

const std::string kShake = std::string(BINPICK_TEST_DATA) + "/scenes/shake.yaml";

TEST(TrialWorkspace, ReusedAcrossTrialsGivesTheRecordsOfFreshTrials) {
  TrialContext context = load_context(load_scene(kShake));
  context.scene.sensor = sensor_preset(SensorPreset::kLightSection);  // every sensing effect on
  TrialWorkspace workspace(context);
  // Trial 1 through the workspace first: what it leaves in the range finder and the buffers
  // (remembered lone-object counts, images) must not show in trial 0 after it.
  const Json first = run_trial(context, context.scene.seed, 1, {}, &workspace).record;
  ASSERT_EQ(first["status"], "ok");
  const Json fresh = run_trial(context, context.scene.seed, 0, {}).record;
  const Json reused = run_trial(context, context.scene.seed, 0, {}, &workspace).record;
  ASSERT_EQ(fresh["status"], "ok");
  EXPECT_GT(fresh["picks"].size(), 0u);
  EXPECT_NE(first.dump(), fresh.dump());
  EXPECT_EQ(fresh.dump(), reused.dump());
}

TEST(TrialWorkspace, AWorkspaceOfAnotherContextIsRefused) {
  const TrialContext a = load_context(load_scene(kShake));
  const TrialContext b = load_context(load_scene(kShake));
  TrialWorkspace workspace(a);
  try {
    (void)run_trial(b, b.scene.seed, 0, {}, &workspace);
    FAIL() << "no error";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "run_trial: the workspace was built for another TrialContext");
  }
}

}  // namespace
}  // namespace binpick::app
