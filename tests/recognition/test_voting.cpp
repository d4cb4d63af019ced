// Dot votes from scene pairs: the known rotation from two planes, a cylinder's two orientations,
// size and distance checks, symmetric duplicates.
#include "../../recognition/src/pairs.hpp"

#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

int votes_near(const std::vector<Vote>& votes, const Eigen::Matrix3d& R, double tol = 1e-6) {
  int n = 0;
  for (const auto& v : votes)
    if (rotation_angle(v.R_CO, R) < tol) ++n;
  return n;
}

TEST(MatchPairs, TwoPlanesAtAKnownAngleGiveTheKnownRotation) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  Rng rng(11);
  const Eigen::Matrix3d R = random_rotation(rng);
  const Pose X_CO = make_pose(R, {0.0, 0.0, 0.8});
  SceneFeatures scene;
  scene.planes.push_back(scene_plane_of(box.planes[0], X_CO));  // +z face
  scene.planes.push_back(scene_plane_of(box.planes[5], X_CO));  // -y face
  // The test only checks rotations: pretend both face the camera by placing them in front of it.
  for (auto& p : scene.planes)
    if (p.normal_C.dot(p.centroid_C) > 0) p.centroid_C = -p.centroid_C;
  RecognitionParams params;
  PairMatchCounts counts;
  const auto votes = match_pairs(box, 0, scene, params, counts);
  EXPECT_EQ(counts.scene_pairs, 1);
  // Sizes single out top/bottom and front/back faces; without declared symmetries the four
  // rotations R·{I, half turns} all fit.
  EXPECT_EQ(votes_near(votes, R), 1);
  for (const auto& v : votes) {
    const Eigen::Matrix3d S = R.transpose() * v.R_CO;
    EXPECT_LT((S.cwiseAbs() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6) << "not a half turn of R";
  }
}

TEST(MatchPairs, DeclaredSymmetryLeavesOneVotePerScenePair) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, true);
  const Pose X_CO = make_pose(rot({1, 1, 0}, 0.7), {0.0, 0.0, 0.8});
  SceneFeatures scene;
  add_visible_planes(box, X_CO, scene);
  ASSERT_EQ(scene.planes.size(), 3u);
  RecognitionParams params;
  PairMatchCounts counts;
  const auto votes = match_pairs(box, 0, scene, params, counts);
  // Each of the 3 scene pairs votes once for the true orientation (the symmetric correspondences
  // fold onto it and count once); smaller side patches also fit larger faces: invalid votes.
  int true_votes = 0;
  for (const auto& v : votes)
    if (symmetric_rotation_angle(v.R_CO, X_CO.linear(), box.symmetries) < 1e-6) ++true_votes;
  EXPECT_EQ(true_votes, 3);
  PairMatchCounts plain_counts;
  const auto plain = match_pairs(make_box_model({0.05, 0.03, 0.02}, false), 0, scene, params, plain_counts);
  int plain_true = 0;
  for (const auto& v : plain)
    if (symmetric_rotation_angle(v.R_CO, X_CO.linear(), box.symmetries) < 1e-6) ++plain_true;
  EXPECT_EQ(plain_true, 12);  // without declared symmetry: 4 rotations R·S per pair
}

ObjectModel make_shaft_model() {
  // A cylinder along z (r = 0.02, half length 0.05) with a flat whose normal is +x.
  ObjectModel m;
  m.name = "shaft";
  m.planes = {make_face(Eigen::Vector3d::UnitX(), {0.015, 0, 0}, Eigen::Vector3d::UnitY(), 0.01, 0.05)};
  CylindricalFeature c;
  c.axis_O = Eigen::Vector3d::UnitZ();
  c.radius = 0.02;
  c.half_length = 0.05;
  c.area = 2 * M_PI * 0.02 * 0.1;
  m.cylinders = {c};
  m.mesh = make_box_mesh({0.02, 0.02, 0.05});
  m.symmetries = {Eigen::Matrix3d::Identity()};
  finish_model(m);
  return m;
}

TEST(MatchPairs, CylinderAxisSignGivesTwoOrientations) {
  const ObjectModel shaft = make_shaft_model();
  const Eigen::Matrix3d R = rot({0.2, 1.0, 0.3}, 2.1);
  const Pose X_CO = make_pose(R, {0.01, -0.02, 0.7});
  SceneFeatures scene;
  ScenePlane flat = scene_plane_of(shaft.planes[0], X_CO);
  if (flat.normal_C.dot(flat.centroid_C) > 0) flat.centroid_C = -flat.centroid_C;
  scene.planes.push_back(flat);
  SceneCylinder cyl;
  cyl.axis_C = -(R * Eigen::Vector3d::UnitZ());  // the sign a segmentation reports is arbitrary
  cyl.center_C = X_CO.translation();
  cyl.radius = 0.02;
  cyl.half_length = 0.04;
  scene.cylinders.push_back(cyl);
  RecognitionParams params;
  PairMatchCounts counts;
  const auto votes = match_pairs(shaft, 0, scene, params, counts);
  ASSERT_EQ(votes.size(), 2u);
  EXPECT_EQ(votes_near(votes, R), 1);
  EXPECT_EQ(votes_near(votes, R * rot(Eigen::Vector3d::UnitX(), M_PI)), 1);

  // A cylinder of the wrong radius does not match.
  scene.cylinders[0].radius = 0.04;
  PairMatchCounts counts2;
  EXPECT_TRUE(match_pairs(shaft, 0, scene, params, counts2).empty());
}

TEST(MatchPairs, PatchLargerThanEveryFaceGivesNoVote) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  const Pose X_CO = make_pose(rot({1, 1, 0}, 0.7), {0.0, 0.0, 0.8});
  SceneFeatures scene;
  add_visible_planes(box, X_CO, scene);
  scene.planes[0].rect_half_u *= 3.0;  // a merged patch
  scene.planes[0].area *= 3.0;
  RecognitionParams params;
  PairMatchCounts counts;
  const auto votes = match_pairs(box, 0, scene, params, counts);
  for (const auto& v : votes) EXPECT_NE(v.scene[0].index, 0);
  EXPECT_GE(votes.size(), 1u);
}

TEST(MatchPairs, FarApartPairsAreSkippedAndCounted) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  SceneFeatures scene;
  add_visible_planes(box, make_pose(rot({1, 1, 0}, 0.7), {-0.5, 0.0, 0.8}), scene);
  add_visible_planes(box, make_pose(rot({1, 1, 0}, 0.7), {0.5, 0.0, 0.8}), scene);
  ASSERT_EQ(scene.planes.size(), 6u);
  RecognitionParams params;
  PairMatchCounts counts;
  const auto votes = match_pairs(box, 0, scene, params, counts);
  EXPECT_EQ(counts.scene_pairs, 15);
  EXPECT_EQ(counts.far_pairs, 9);
  EXPECT_EQ(counts.comparisons, 6 * 30);
  for (const auto& v : votes) EXPECT_EQ(v.scene[0].index / 3, v.scene[1].index / 3);
}

}  // namespace
}  // namespace binpick::recognition
