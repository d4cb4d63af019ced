#include "binpick/planning/environment.hpp"

#include "binpick/core/error.hpp"
#include "planning_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::planning {
namespace {

int count(const Environment& env, BoxKind kind) {
  int n = 0;
  for (const auto& b : env.boxes) n += b.kind == kind;
  return n;
}

TEST(BuildEnvironment, ConditionsSelectTheBoxes) {
  testing::Fig16 s;
  s.possible[0].X_WO_representatives.push_back(testing::at(0.05, 0.07, 0.04));
  const Environment dp = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  EXPECT_EQ(count(dp, BoxKind::kReliable), 2);
  EXPECT_EQ(count(dp, BoxKind::kUncertain), 2);  // one per representative pose
  EXPECT_EQ(count(dp, BoxKind::kKnown), 0);
  EXPECT_EQ(count(dp, BoxKind::kBin), 5);
  const Environment d = build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{});
  EXPECT_EQ(count(d, BoxKind::kUncertain), 0);
  EXPECT_EQ(count(d, BoxKind::kReliable), 2);
  const Environment k = build_environment(s.models, s.detected, s.possible, Condition::kKnown, BinParams{}, s.known);
  EXPECT_EQ(count(k, BoxKind::kKnown), 3);
  EXPECT_EQ(count(k, BoxKind::kReliable), 0);
  EXPECT_EQ(count(k, BoxKind::kUncertain), 0);
  // Boxes are the model's boundary box at the object pose.
  EXPECT_TRUE(dp.boxes[0].box_W.X_AB.translation().isApprox(Eigen::Vector3d(0.05, 0, 0.06)));
  EXPECT_EQ(dp.boxes[3].source, 0);
}

TEST(BuildEnvironment, PossibleObjectsOutsideTheBinAreDropped) {
  testing::Fig16 s;
  s.possible[0].X_WO_representatives = {testing::at(0.05, 0.07, 0.04), testing::at(0.35, 0.0, 0.04),
                                        testing::at(0.0, -0.30, 0.04), testing::at(0.0, 0.0, -0.10)};
  const Environment dp = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  EXPECT_EQ(count(dp, BoxKind::kUncertain), 1);  // beyond a wall (x, y) or under the floor: impossible
}

TEST(BuildEnvironment, PossibleObjectsCentredInADetectedBoxAreDropped) {
  testing::Fig16 s;
  // Detected object 1 is at (0.05, 0, 0.06) with a 100 x 60 x 40 mm box; a low-peak copy turned
  // 30 deg about z and 1 cm off is inside it, Fig. 16's object 3 beside it is not.
  s.possible[0].X_WO_representatives = {testing::at(0.06, 0.0, 0.06, 0.5), testing::at(0.05, 0.06, 0.04)};
  const Environment dp = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  ASSERT_EQ(count(dp, BoxKind::kUncertain), 1);
  for (const auto& b : dp.boxes) {
    if (b.kind == BoxKind::kUncertain) {
      EXPECT_TRUE(b.box_W.X_AB.translation().isApprox(Eigen::Vector3d(0.05, 0.06, 0.04)));
    }
  }
}

TEST(BuildEnvironment, BinBoxesEncloseTheInnerVolume) {
  const auto bin = bin_boxes(BinParams{});
  ASSERT_EQ(bin.size(), 5u);
  EXPECT_TRUE(bin[0].box_W.contains({0.2, 0.15, -0.005}));  // floor under a corner
  EXPECT_FALSE(bin[0].box_W.contains({0.0, 0.0, 0.0005}));
  EXPECT_TRUE(bin[2].box_W.contains({0.205, 0.0, 0.19}));  // +x wall near the rim
  EXPECT_FALSE(bin[2].box_W.contains({0.199, 0.0, 0.1}));
  EXPECT_TRUE(bin[4].box_W.contains({0.0, 0.155, 0.1}));
}

TEST(BuildEnvironment, BadPoseIsRejected) {
  testing::Fig16 s;
  s.possible[0].X_WO_representatives[0].linear() *= 2.0;
  EXPECT_THROW((void)build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{}), InputError);
  EXPECT_NO_THROW((void)build_environment(s.models, s.detected, s.possible, Condition::kDetected, BinParams{}));
}

}  // namespace
}  // namespace binpick::planning
