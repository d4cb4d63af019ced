// A settled pile is at rest of itself, not held by the settle's freezing: let every body move
// again and none goes anywhere.
#include "binpick/core/model_io.hpp"
#include "binpick/core/rng.hpp"
#include "binpick/core/scene.hpp"
#include "binpick/sim/world.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <string>

namespace binpick::sim {
namespace {

// The largest displacement (m) of any body when a dropped heap of the default scene's 20 castings
// is shaken at zero speed: every body is simulated again until the pile settles anew.
double largest_motion_after_drop(std::uint64_t seed) {
  const Scene scene = load_scene(std::string(BINPICK_SOURCE_DIR) + "/scenes/default.yaml");
  const ObjectModel casting = load_model(std::string(BINPICK_SOURCE_DIR) + "/models/casting/casting.yaml");
  World world(scene, {casting});
  Rng drop = make_rng(seed, 0, "drop");
  EXPECT_TRUE(world.populate(drop).settled);
  const auto before = world.ground_truth();
  Rng still = make_rng(seed, 0, "still");
  EXPECT_TRUE(world.shake(still, 0.0).settled);
  const auto after = world.ground_truth();
  double largest = 0.0;
  for (std::size_t i = 0; i < before.size(); ++i)
    largest = std::max(largest, (after[i].X_WO.translation() - before[i].X_WO.translation()).norm());
  return largest;
}

TEST(SettleSupport, DroppedHeapStaysWhereItSettled) {
  // Seeds 3 and 15: bodies frozen while they only began to tip used to stay there; let go, they
  // fell 20 mm and 10.5 mm (the other bodies move well under 2 mm at these seeds either way).
  for (std::uint64_t seed : {3u, 15u}) EXPECT_LT(largest_motion_after_drop(seed), 0.002) << "seed " << seed;
}

}  // namespace
}  // namespace binpick::sim
