// Positions from plane correspondences: three planes give the exact position, two planes a line
// bounded by the rectangles, clustering separates objects with the same orientation.
#include "../../recognition/src/positions.hpp"

#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

struct PeakSetup {
  std::vector<Vote> votes;
  std::vector<Peak> peaks;
};

PeakSetup setup(const ObjectModel& model, const SceneFeatures& scene, const RecognitionParams& params) {
  PeakSetup s;
  PairMatchCounts counts;
  s.votes = match_pairs(model, 0, scene, params, counts);
  HoughSpace h(params.hough_bin);
  for (std::size_t i = 0; i < s.votes.size(); ++i) h.add(s.votes[i].R_CO_folded, static_cast<int>(i));
  s.peaks = find_peaks(h, s.votes, model, 0, params);
  return s;
}

const Peak* peak_near(const PeakSetup& s, const Eigen::Matrix3d& R, const ObjectModel& m) {
  for (const auto& p : s.peaks)
    if (symmetric_rotation_angle(p.R_CO, R, m.symmetries) < 1e-3) return &p;
  return nullptr;
}

TEST(ClusterPositions, ThreePlanesGiveTheExactPosition) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, true);
  const Pose X_CO = make_pose(rot({1, 1, 0.2}, 0.8), {0.03, -0.02, 0.75});
  SceneFeatures scene;
  ASSERT_EQ(add_visible_planes(box, X_CO, scene), 3);
  RecognitionParams params;
  params.low_threshold = 1;
  const PeakSetup s = setup(box, scene, params);
  const Peak* p = peak_near(s, X_CO.linear(), box);
  ASSERT_NE(p, nullptr);
  const auto clusters = cluster_positions(*p, s.votes, box, scene, params.cluster_radius, 0.005);
  ASSERT_GE(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].votes.size(), 3u);
  EXPECT_TRUE(clusters[0].determined);
  EXPECT_LT((clusters[0].t_CO - X_CO.translation()).norm(), 1e-9);
}

TEST(VoteLine, TwoPlanesGiveALineThroughTheTruthBoundedByTheFaces) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, false);
  const Pose X_CO = make_pose(rot({1, 0.3, 0.2}, 2.5), {0.0, 0.05, 0.8});
  SceneFeatures scene;
  scene.planes.push_back(scene_plane_of(box.planes[0], X_CO));  // +z: 0.1 x 0.06
  scene.planes.push_back(scene_plane_of(box.planes[4], X_CO));  // +y: 0.04 x 0.1
  Vote v;
  v.scene = {SceneRef{FeatureType::kPlane, 0}, SceneRef{FeatureType::kPlane, 1}};
  v.model_feature = {FeatureRef{FeatureType::kPlane, 0}, FeatureRef{FeatureType::kPlane, 4}};
  VoteLine line = vote_line(v, 0, X_CO.linear(), box, scene, 0.0);
  ASSERT_TRUE(line.valid);
  ASSERT_FALSE(line.is_point());
  EXPECT_LT(std::abs(line.direction_C.dot(X_CO.linear() * Eigen::Vector3d::UnitX())), 1.0 + 1e-12);
  EXPECT_GT(std::abs(line.direction_C.dot(X_CO.linear() * Eigen::Vector3d::UnitX())), 1.0 - 1e-9);
  EXPECT_LT(distance_to_line(line, X_CO.translation(), 0.0), 1e-9);
  // Full faces leave no room along the edge.
  EXPECT_LT(line.s_max - line.s_min, 1e-8);

  // A patch half as long leaves 5 cm of freedom along the edge (x of the object).
  scene.planes[0].rect_half_u = 0.025;
  scene.planes[1].rect_half_v = 0.025;
  line = vote_line(v, 0, X_CO.linear(), box, scene, 0.0);
  ASSERT_TRUE(line.valid);
  EXPECT_NEAR(line.s_max - line.s_min, 0.05, 1e-8);
  EXPECT_LT(distance_to_line(line, X_CO.translation(), 0.0), 1e-9);

  // A patch that cannot lie in its face where the other patch lies in its own: no valid line.
  scene.planes[0].rect_center_C += 0.3 * scene.planes[0].rect_axis_u_C;
  EXPECT_FALSE(vote_line(v, 0, X_CO.linear(), box, scene, 0.0).valid);
}

TEST(ClusterPositions, SeparatesObjectsWithTheSameOrientation) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, true);
  const Eigen::Matrix3d R = rot({1, 1, 0.2}, 0.8);
  const Pose X_a = make_pose(R, {0.0, 0.0, 0.75}), X_b = make_pose(R, {0.07, 0.03, 0.78});
  SceneFeatures scene;
  add_visible_planes(box, X_a, scene);
  add_visible_planes(box, X_b, scene);
  RecognitionParams params;
  const PeakSetup s = setup(box, scene, params);
  const Peak* p = peak_near(s, R, box);
  ASSERT_NE(p, nullptr);
  EXPECT_GE(p->height(), 6);
  const auto clusters = cluster_positions(*p, s.votes, box, scene, params.cluster_radius, 0.005);
  ASSERT_GE(clusters.size(), 2u);
  EXPECT_EQ(clusters[0].votes.size(), 3u);
  EXPECT_EQ(clusters[1].votes.size(), 3u);
  const double da = std::min((clusters[0].t_CO - X_a.translation()).norm(), (clusters[1].t_CO - X_a.translation()).norm());
  const double db = std::min((clusters[0].t_CO - X_b.translation()).norm(), (clusters[1].t_CO - X_b.translation()).norm());
  EXPECT_LT(da, 1e-9);
  EXPECT_LT(db, 1e-9);
}

}  // namespace
}  // namespace binpick::recognition
