// Rival poses of one object: which single-face pose gives way to a rival that explains the same
// confirmed cells better, and which pairs are not rivals at all.
#include "../../recognition/src/rivals.hpp"

#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

#include <numeric>

namespace binpick::recognition {
namespace {

std::vector<std::int32_t> cells(int first, int count) {
  std::vector<std::int32_t> c(static_cast<std::size_t>(count));
  std::iota(c.begin(), c.end(), first);
  return c;
}

RivalPose pose(double turn, bool single_face, double score, std::vector<std::int32_t> c) {
  RivalPose r;
  r.R_CO = testing::rot({0.0, 0.0, 1.0}, turn);
  r.single_face = single_face;
  r.score = score;
  r.cells = std::move(c);
  return r;
}

class Rivals : public ::testing::Test {
 protected:
  std::vector<std::vector<Eigen::Matrix3d>> symmetries{testing::make_box_model({0.05, 0.03, 0.02}, false).symmetries};
  RivalParams params;
};

TEST_F(Rivals, HalfTurnedSingleFaceTwinGivesWayToTheBetterExplanation) {
  // The §7 seed-3 case: the twin confirms a few more samples but hides many; the true pose wins.
  const std::vector<RivalPose> poses{pose(M_PI, true, 55.0, cells(0, 40)), pose(0.0, false, 115.0, cells(5, 40))};
  EXPECT_EQ(beaten_rivals(poses, symmetries, params), (std::vector<char>{1, 0}));
  // In either order.
  const std::vector<RivalPose> swapped{poses[1], poses[0]};
  EXPECT_EQ(beaten_rivals(swapped, symmetries, params), (std::vector<char>{0, 1}));
}

TEST_F(Rivals, PoseFromPairVotesIsNotDisplacedBySingleFacePose) {
  const std::vector<RivalPose> poses{pose(M_PI, false, 20.0, cells(0, 40)), pose(0.0, true, 115.0, cells(0, 40))};
  EXPECT_EQ(beaten_rivals(poses, symmetries, params), (std::vector<char>{0, 0}));
}

TEST_F(Rivals, TwoSingleFacePosesTheWorseGivesWay) {
  const std::vector<RivalPose> poses{pose(0.0, true, 100.0, cells(0, 30)), pose(1.0, true, 80.0, cells(0, 30))};
  EXPECT_EQ(beaten_rivals(poses, symmetries, params), (std::vector<char>{0, 1}));
}

TEST_F(Rivals, WithinTheMarginBothStay) {
  const std::vector<RivalPose> poses{pose(0.0, true, 100.0, cells(0, 30)),
                                     pose(M_PI, true, 100.0 - 0.9 * params.margin, cells(0, 30))};
  EXPECT_EQ(beaten_rivals(poses, symmetries, params), (std::vector<char>{0, 0}));
}

TEST_F(Rivals, PosesOnDifferentPixelsAreNotRivals) {
  // Half of the smaller one's cells shared is enough; fewer is another object beside it.
  const std::vector<RivalPose> half{pose(0.0, true, 10.0, cells(0, 40)), pose(M_PI, false, 100.0, cells(20, 40))};
  EXPECT_EQ(beaten_rivals(half, symmetries, params), (std::vector<char>{1, 0}));
  const std::vector<RivalPose> beside{pose(0.0, true, 10.0, cells(0, 40)), pose(M_PI, false, 100.0, cells(21, 40))};
  EXPECT_EQ(beaten_rivals(beside, symmetries, params), (std::vector<char>{0, 0}));
}

TEST_F(Rivals, PosesWithoutConfirmedCellsAreNotRivals) {
  // A hypothesis outside the image confirms nothing; it must not beat anything by sharing nothing.
  const std::vector<RivalPose> poses{pose(0.0, true, -70.0, cells(0, 30)), pose(M_PI, false, 0.0, {})};
  EXPECT_EQ(beaten_rivals(poses, symmetries, params), (std::vector<char>{0, 0}));
  // Nor do a few shared cells make rivals.
  const std::vector<RivalPose> few{pose(0.0, true, 0.0, cells(0, 8)), pose(M_PI, false, 100.0, cells(0, 8))};
  EXPECT_EQ(beaten_rivals(few, symmetries, params), (std::vector<char>{0, 0}));
}

TEST_F(Rivals, NearlyTheSamePoseOrAnotherModelIsNotARival) {
  const std::vector<RivalPose> same{pose(0.0, true, 10.0, cells(0, 30)),
                                    pose(0.5 * params.min_angle, false, 100.0, cells(0, 30))};
  EXPECT_EQ(beaten_rivals(same, symmetries, params), (std::vector<char>{0, 0}));
  symmetries.push_back(symmetries[0]);
  std::vector<RivalPose> other{pose(0.0, true, 10.0, cells(0, 30)), pose(M_PI, false, 100.0, cells(0, 30))};
  other[1].model = 1;
  EXPECT_EQ(beaten_rivals(other, symmetries, params), (std::vector<char>{0, 0}));
}

TEST_F(Rivals, SymmetricModelsTurnIsNoRival) {
  // A half turn the model's symmetry maps onto itself is the same pose.
  const std::vector<std::vector<Eigen::Matrix3d>> symmetric{testing::make_box_model({0.05, 0.03, 0.02}, true).symmetries};
  const std::vector<RivalPose> poses{pose(0.0, true, 10.0, cells(0, 30)), pose(M_PI, false, 100.0, cells(0, 30))};
  EXPECT_EQ(beaten_rivals(poses, symmetric, params), (std::vector<char>{0, 0}));
}

}  // namespace
}  // namespace binpick::recognition
