// World::shake, the loop's answer to a frame with no safe pick: the pile moves, stays in the
// bin, settles again, and does so identically for the same seed.
#include "binpick/sim/world.hpp"

#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace binpick::sim {
namespace {

using sim_test::make_casting_model;
using sim_test::make_scene;

double largest_move(const std::vector<ObjectState>& before, const std::vector<ObjectState>& after) {
  double m = 0.0;
  for (std::size_t i = 0; i < before.size() && i < after.size(); ++i)
    if (before[i].in_bin && after[i].in_bin) m = std::max(m, (after[i].X_WO.translation() - before[i].X_WO.translation()).norm());
  return m;
}

/// Ten castings dropped and settled in the test bin, ready to be shaken.
World settled_pile() {
  World w(make_scene(10), {make_casting_model()});
  Rng drop = make_rng(5, 0, "drop");
  EXPECT_TRUE(w.populate(drop).settled);
  return w;
}

TEST(Shake, PileMovesStaysInTheBinAndSettles) {
  World w = settled_pile();
  const auto before = w.ground_truth();
  Rng shake = make_rng(5, 0, "shake");
  const SettleReport r = w.shake(shake, 0.3);
  EXPECT_TRUE(r.settled);
  EXPECT_TRUE(r.left_bin.empty());
  EXPECT_EQ(w.in_bin().size(), 10u);
  // 0.3 m/s against floor friction slides a part a few centimetres.
  EXPECT_GT(largest_move(before, w.ground_truth()), 0.01);
}

TEST(Shake, ZeroSpeedLeavesTheSettledPileInPlace) {
  World w = settled_pile();
  const auto before = w.ground_truth();
  Rng shake = make_rng(5, 0, "shake");
  EXPECT_TRUE(w.shake(shake, 0.0).settled);
  EXPECT_LT(largest_move(before, w.ground_truth()), 0.002);
}

TEST(Shake, SameSeedSamePoses) {
  const Scene scene = make_scene(10);
  const auto run = [&] {
    World w(scene, {make_casting_model()});
    Rng drop = make_rng(7, 1, "drop");
    w.populate(drop);
    Rng shake = make_rng(7, 1, "shake");
    w.shake(shake, 0.3);
    return w.ground_truth();
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 16; ++k) EXPECT_EQ(a[i].X_WO.matrix().data()[k], b[i].X_WO.matrix().data()[k]) << "object " << i;
}

}  // namespace
}  // namespace binpick::sim
