// The loop's answer to a frame with no safe pick: shake the bin and look again, at most
// loop.max_shakes times; with 0 the trial ends at that frame.
#include "binpick/app/commands.hpp"
#include "binpick/app/trial.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

namespace binpick::app {
namespace {

const std::string kShakeScene = std::string(BINPICK_TEST_DATA) + "/scenes/shake.yaml";

int count_shaken(const Json& record) {
  int n = 0;
  for (const Json& p : record["picks"]) n += p.contains("shaken") ? 1 : 0;
  return n;
}

TEST(ShakeLoop, NoSafePickShakesUpToTheLimitThenStops) {
  const TrialContext context = load_context(load_scene(kShakeScene));
  ASSERT_EQ(context.scene.loop.max_shakes, 2);
  int shaken_trials = 0;
  for (std::uint64_t trial = 0; trial < 3; ++trial) {
    const Json r = run_trial(context, context.scene.seed, trial, {}).record;
    ASSERT_EQ(r["status"], "ok");
    const int shakes = r["shakes"].get<int>();
    EXPECT_LE(shakes, 2);
    EXPECT_EQ(count_shaken(r), shakes);
    // A trial only ends on a frame with no safe pick once every shake is spent.
    if (r["stop"] == "no-safe-pick") {
      EXPECT_EQ(shakes, 2) << "trial " << trial;
    }
    // Every shaken frame was one with no safe pick, and the loop went on after it.
    const Json& picks = r["picks"];
    for (std::size_t i = 0; i < picks.size(); ++i) {
      if (!picks[i].contains("shaken")) continue;
      EXPECT_EQ(picks[i]["outcome"], "no-safe-pick");
      EXPECT_LT(i + 1, picks.size()) << "trial " << trial << ": nothing after a shake";
    }
    shaken_trials += shakes > 0;
  }
  EXPECT_GT(shaken_trials, 0) << "no trial of this dense scene met a frame with no safe pick";
}

TEST(ShakeLoop, WithoutShakesTheFirstFrameWithNoSafePickEndsTheTrial) {
  TrialContext context = load_context(load_scene(kShakeScene));
  context.scene.loop.max_shakes = 0;
  for (std::uint64_t trial = 0; trial < 3; ++trial) {
    const Json r = run_trial(context, context.scene.seed, trial, {}).record;
    EXPECT_EQ(r["shakes"].get<int>(), 0);
    EXPECT_EQ(count_shaken(r), 0);
    const Json& picks = r["picks"];
    for (std::size_t i = 0; i + 1 < picks.size(); ++i) EXPECT_NE(picks[i]["outcome"], "no-safe-pick");
  }
}

}  // namespace
}  // namespace binpick::app
