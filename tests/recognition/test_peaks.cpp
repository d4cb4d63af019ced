// Peaks: a symmetric model folds its votes into one peak; high and low peaks; determinism.
#include "../../recognition/src/hough.hpp"

#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

std::vector<Peak> peaks_for(const ObjectModel& model, const SceneFeatures& scene, const RecognitionParams& params,
                            std::vector<Vote>& votes) {
  PairMatchCounts counts;
  votes = match_pairs(model, 0, scene, params, counts);
  HoughSpace h(params.hough_bin);
  for (std::size_t i = 0; i < votes.size(); ++i) h.add(votes[i].R_CO_folded, static_cast<int>(i));
  return find_peaks(h, votes, model, 0, params);
}

TEST(FindPeaks, CubeSymmetryFoldsVotesIntoOnePeak) {
  const ObjectModel cube = make_cube_model(0.02);
  Rng rng(21);
  const Pose X_CO = make_pose(rot({0.3, -0.4, 1.0}, 0.9), {0.0, 0.0, 0.7});
  SceneFeatures scene;
  ASSERT_EQ(add_visible_planes(cube, X_CO, scene), 3);
  RecognitionParams params;
  params.low_threshold = 1;
  std::vector<Vote> votes;
  const auto folded = peaks_for(cube, scene, params, votes);
  ASSERT_EQ(votes.size(), 3u);  // one per scene pair: the 24 correspondences coincide
  ASSERT_EQ(folded.size(), 1u);
  EXPECT_EQ(folded[0].height(), 3);
  EXPECT_LT(symmetric_rotation_angle(folded[0].R_CO, X_CO.linear(), cube.symmetries), 1e-6);

  // The same cube without declared symmetries: 24 equivalent orientations, 3 votes each.
  ObjectModel plain = cube;
  plain.symmetries = {Eigen::Matrix3d::Identity()};
  const auto spread = peaks_for(plain, scene, params, votes);
  EXPECT_EQ(votes.size(), 72u);
  EXPECT_EQ(spread.size(), 24u);
  for (const auto& p : spread) EXPECT_EQ(p.height(), 3);
}

TEST(FindPeaks, HighAndLowPeaksFromObjectsWithManyAndFewFaces) {
  const ObjectModel l_block = make_l_block_model();
  SceneFeatures scene;
  // Seen obliquely: four or five faces. Box-like faces at right angles also give invalid peaks.
  const Pose X_a = make_pose(rot({1, 0, 0}, M_PI) * rot({0.3, 0.2, 1}, 0.6) * rot({1, -1, 0}, 0.35), {-0.3, 0.0, 0.8});
  const int faces_a = add_visible_planes(l_block, X_a, scene);
  const Pose X_b = make_pose(rot({0.2, 1, 0}, 2.0), {0.3, 0.0, 0.8});
  ASSERT_EQ(add_two_visible_planes(l_block, X_b, scene), 2);
  RecognitionParams params;
  params.low_threshold = 1;
  std::vector<Vote> votes;
  const auto peaks = peaks_for(l_block, scene, params, votes);
  ASSERT_FALSE(peaks.empty());
  EXPECT_GE(faces_a, 4);
  EXPECT_TRUE(peaks[0].high);
  EXPECT_LT(rotation_angle(peaks[0].R_CO, X_a.linear()), 1e-6);
  bool low_b = false;
  for (const auto& p : peaks)
    if (!p.high && rotation_angle(p.R_CO, X_b.linear()) < 1e-6) low_b = true;
  EXPECT_TRUE(low_b);
  for (std::size_t i = 1; i < peaks.size(); ++i) EXPECT_LE(peaks[i].height(), peaks[i - 1].height());

  // Deterministic: the same input gives the same peaks in the same order.
  std::vector<Vote> votes2;
  const auto again = peaks_for(l_block, scene, params, votes2);
  ASSERT_EQ(again.size(), peaks.size());
  for (std::size_t i = 0; i < peaks.size(); ++i) EXPECT_EQ(again[i].votes, peaks[i].votes);
}

TEST(FindPeaks, NoVotesNoPeaks) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, true);
  RecognitionParams params;
  std::vector<Vote> votes;
  EXPECT_TRUE(peaks_for(box, SceneFeatures{}, params, votes).empty());
}

}  // namespace
}  // namespace binpick::recognition
