// Point-pair votes, self-occlusion of model samples and refinement onto the range image: the table
// holds every pair within reach but those on one face, a scene made of the model's own points votes its pose, and a bin of
// caps (a plane and a coaxial cylinder only: no pair of features fixes their pose) is recognized.
#include "binpick/core/model_extract.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "binpick/recognition/recognize.hpp"
#include "../../recognition/src/depth_refine.hpp"
#include "../../recognition/src/point_pairs.hpp"
#include "../../recognition/src/visibility.hpp"

#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace binpick::recognition {
namespace {

// A closed prism along z approximating a cylinder: radius r, height 2h, `segments` sides.
TriangleMesh cylinder_mesh(double r, double h, int segments) {
  TriangleMesh m;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), -h);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), h);
  }
  const int centre = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -h);
  m.vertices.emplace_back(0, 0, h);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(2 * i, 2 * j, 2 * j + 1);
    m.triangles.emplace_back(2 * i, 2 * j + 1, 2 * i + 1);
    m.triangles.emplace_back(centre, 2 * j, 2 * i);
    m.triangles.emplace_back(centre + 1, 2 * i + 1, 2 * j + 1);
  }
  return m;
}

TEST(PointPairs, TableHoldsEveryOrderedPairWithinReachExceptThoseOnOneFace) {
  const ObjectModel box = testing::make_box_model(Eigen::Vector3d(0.03, 0.02, 0.01), false);
  const PointPairModel m = make_point_pair_model(box, 0.006, 15);
  ASSERT_GT(m.p_O.size(), 20u);
  std::size_t within = 0;
  for (std::size_t r = 0; r < m.p_O.size(); ++r)
    for (std::size_t i = 0; i < m.p_O.size(); ++i)
      // On a box, two points with one normal lie on one face: those pairs are left out.
      if (i != r && (m.p_O[i] - m.p_O[r]).norm() <= static_cast<float>(m.max_distance) && m.n_O[i].dot(m.n_O[r]) < 0.99f)
        ++within;
  EXPECT_EQ(m.entries.size(), within);
  EXPECT_EQ(m.begin.back(), within);
  for (std::size_t r = 0; r < m.p_O.size(); ++r) EXPECT_NEAR(m.n_O[r].norm(), 1.0f, 1e-5f);
}

TEST(PointPairs, TheModelsOwnPointsVoteItsPose) {
  const ObjectModel block = testing::make_l_block_model();
  const PointPairModel m = make_point_pair_model(block, 0.005, 15);
  const Pose X_CO = testing::make_pose(testing::rot(Eigen::Vector3d(0.3, -1.0, 0.4), 0.9), Eigen::Vector3d(0.05, -0.02, 0.8));
  ScenePoints scene;
  for (std::size_t i = 0; i < m.p_O.size(); ++i) {
    scene.p_C.push_back((X_CO * m.p_O[i].cast<double>()).cast<float>());
    scene.n_C.push_back((X_CO.linear() * m.n_O[i].cast<double>()).cast<float>());
  }
  const std::vector<PointPairPose> poses = vote_point_pairs(m, scene, 3, 5);
  ASSERT_GT(poses.size(), 5u);
  int right = 0;
  for (const auto& p : poses)
    if (rotation_angle(p.X_CO.linear(), X_CO.linear()) < 0.25 && (p.X_CO.translation() - X_CO.translation()).norm() < 0.01)
      ++right;
  // Every reference lies on the model, so most of them find the pose within a bin.
  EXPECT_GT(right, static_cast<int>(poses.size()) / 2) << right << " of " << poses.size();
}

TEST(ViewSamples, APartHidesItsOwnInnerCorner) {
  // The L-block (two boxes) seen along +x: the tall box's +x face below the riser lies behind the
  // short box and is hidden; the riser above it and the short box's end are seen.
  const ObjectModel block = testing::make_l_block_model();
  const SurfaceSamples all = sample_surface(block, 0.002);
  const Eigen::Vector3d along = Eigen::Vector3d(1.0, 0.0, 0.05).normalized();
  const std::vector<char> seen = seen_along(block.mesh, all, along, 0.0005, 0.0005);
  int facing = 0, hidden = 0;
  for (std::size_t i = 0; i < all.p_O.size(); ++i)
    if (all.n_O[i].dot(along) > 0.0) {
      ++facing;
      hidden += seen[i] ? 0 : 1;
    }
  EXPECT_GT(facing, 50);
  EXPECT_GT(hidden, 10);
  // A convex box hides nothing it faces.
  const ObjectModel box = testing::make_box_model(Eigen::Vector3d(0.03, 0.02, 0.01), false);
  const SurfaceSamples box_samples = sample_surface(box, 0.002);
  const std::vector<char> box_seen =
      seen_along(box.mesh, box_samples, Eigen::Vector3d(0.2, 0.3, 1.0).normalized(), 0.0005, 0.0005);
  for (std::size_t i = 0; i < box_samples.p_O.size(); ++i)
    if (box_samples.n_O[i].dot(Eigen::Vector3d(0.2, 0.3, 1.0).normalized()) > 0.0) EXPECT_TRUE(box_seen[i]);
}

TEST(RefineToDepth, PullsAnOffsetPoseOntoTheMeasuredSurface) {
  const Eigen::Vector3d half(0.04, 0.025, 0.015);
  const ObjectModel box = testing::make_box_model(half, false);
  const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d(1.0, 0.6, 0.0), 0.6);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  scene.boxes.push_back({R, Eigen::Vector3d(0.0, 0.0, 0.95), half});
  const CameraIntrinsics K;
  const DepthImage depth = test::render(scene, K);
  const Pose truth = testing::make_pose(R, {0.0, 0.0, 0.95});
  Pose start = truth;
  start.linear() = testing::rot(Eigen::Vector3d(0.2, 1.0, 0.3), 0.06) * R;
  start.translation() += Eigen::Vector3d(0.003, -0.002, 0.002);
  int pairs = 0;
  const Pose X = refine_to_depth(sample_surface(box, 0.003), start, depth, K, {}, &pairs);
  EXPECT_GT(pairs, 100);
  EXPECT_LT(rotation_angle(X.linear(), truth.linear()), 0.01);
  EXPECT_LT((X.translation() - truth.translation()).norm(), 0.0005);
}

TEST(RecognizePointPairs, CapsThatNoFeaturePairPosesAreFound) {
  // Caps lying on the floor, tilted: only a flat face and a coaxial cylinder each, so pair votes
  // cannot fix their pose; point pairs can, up to the turn about the axis.
  ObjectModel cap = extract_model(cylinder_mesh(0.03, 0.009, 64), "cap");
  ASSERT_GT(cap.continuous_symmetry_axis_O.norm(), 0.5);
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  std::vector<Pose> truth;
  const std::vector<Eigen::Vector3d> centres{{-0.1, -0.05, 0.9}, {0.08, -0.06, 0.88}, {0.0, 0.08, 0.9}};
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Eigen::Matrix3d R = testing::rot(Eigen::Vector3d(1.0, 0.5 * i, 0.0), 0.3 + 0.25 * i);
    scene.cylinders.push_back({centres[i], R * Eigen::Vector3d::UnitZ(), 0.03, 0.009});
    truth.push_back(testing::make_pose(R, centres[i]));
  }
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  std::vector<GroundTruthObject> gt;
  for (std::size_t i = 0; i < truth.size(); ++i) gt.push_back({static_cast<int>(i), 0, camera.X_WC * truth[i], 1.0});
  RecognitionParams params;
  const EvaluationResult without = evaluate({cap}, recognize({cap}, depth, camera, params), gt);
  params.point_pairs.enabled = true;
  const RecognitionResult r = recognize({cap}, depth, camera, params);
  const EvaluationResult with = evaluate({cap}, r, gt);
  EXPECT_EQ(without.correct, 0);
  EXPECT_EQ(with.correct, 3) << r.detected.size() << " detected, " << r.stats.rejected_by_verify << " rejected";
  EXPECT_EQ(with.false_detections, 0);
  // A cap on the floor ends in a step down to it all round: the outline test keeps every one.
  params.verification.max_outline_continuation = 0.15;
  EXPECT_EQ(evaluate({cap}, recognize({cap}, depth, camera, params), gt).correct, 3);
}

TEST(RecognizePointPairs, APartOutsideTheModelSetGivesNoDetection) {
  // Boxes on the floor, recognized as caps: nothing of the image is a cap. A cap posed into a box's
  // top face explains what it covers (a 6 cm disk on a 5 cm wide face overhangs too little to be
  // seen through); the face carrying on past its outline gives it away.
  ObjectModel cap = extract_model(cylinder_mesh(0.03, 0.009, 64), "cap");
  test::RaycastScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  for (int i = 0; i < 3; ++i)
    scene.boxes.push_back({testing::rot(Eigen::Vector3d(1.0, 0.3 * i, 0.2), 0.4 + 0.3 * i),
                           Eigen::Vector3d(-0.1 + 0.1 * i, 0.02 * i, 0.92), Eigen::Vector3d(0.04, 0.025, 0.015)});
  Camera camera;
  const DepthImage depth = test::render(scene, camera.intrinsics);
  RecognitionParams params;
  params.point_pairs.enabled = true;
  EXPECT_FALSE(recognize({cap}, depth, camera, params).detected.empty());
  params.verification.max_outline_continuation = 0.15;
  EXPECT_TRUE(recognize({cap}, depth, camera, params).detected.empty());
}

}  // namespace
}  // namespace binpick::recognition
