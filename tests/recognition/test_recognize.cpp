// End to end on synthetic scene features: 20 objects detected, a two-face object as a possible
// object, degenerate inputs (no features, a model with one feature, the bin floor alone).
#include "binpick/recognition/recognize.hpp"

#include "binpick/core/error.hpp"
#include "binpick/recognition/evaluate.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

struct SyntheticScene {
  SceneFeatures features;
  std::vector<GroundTruthObject> gt;
};

// `count` objects on a grid 0.2 m apart, 0.75–0.85 m in front of the camera, random orientations
// with at least `min_faces` faces towards the camera (self hiding only, as the paper's simulation).
SyntheticScene make_scene(const ObjectModel& model, int count, std::uint64_t seed, int min_faces, const Camera& camera) {
  SyntheticScene s;
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d t(-0.4 + 0.2 * (i % 5), -0.3 + 0.2 * (i / 5), 0.75 + 0.1 * uniform01(rng));
    Pose X_CO;
    SceneFeatures one;
    do {
      X_CO = make_pose(random_rotation(rng), t);
      one = SceneFeatures{};
    } while (add_visible_planes(model, X_CO, one) < min_faces);
    s.features.planes.insert(s.features.planes.end(), one.planes.begin(), one.planes.end());
    s.gt.push_back({i, 0, camera.X_WC * X_CO, 1.0});
  }
  return s;
}

Camera test_camera() {
  Camera c;
  c.X_WC = make_pose(rot({1, 0, 0}, M_PI), {0.0, 0.0, 1.0});  // looking down from 1 m
  return c;
}

TEST(RecognizeFeatures, TwentyObjectsAllDetectedWithoutFalseDetections) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  const Camera camera = test_camera();
  const SyntheticScene scene = make_scene(models[0], 20, 2024, 4, camera);
  RecognitionParams params;
  const RecognitionResult r = recognize_features(models, scene.features, camera, params);
  const EvaluationResult e = evaluate(models, r, scene.gt);
  EXPECT_EQ(e.correct, 20);
  EXPECT_EQ(e.false_detections, 0);
  for (const auto& o : e.objects) EXPECT_LT(o.mssd_relative, 0.1) << "object " << o.gt_id;
  for (const auto& o : e.objects) EXPECT_LT(o.mssd, 1e-6) << "object " << o.gt_id;
  const auto& st = r.stats;
  EXPECT_EQ(st.planes, static_cast<int>(scene.features.planes.size()));
  EXPECT_EQ(st.scene_pairs, static_cast<long long>(st.planes) * (st.planes - 1) / 2);
  EXPECT_GT(st.votes, 0);
  EXPECT_NEAR(st.votes_pct_of_pairs, 100.0 * st.votes / st.scene_pairs, 1e-9);
  EXPECT_GE(st.high_peaks, 1);
  EXPECT_EQ(st.detected, 20);
  EXPECT_GT(st.hough_dense_bytes, st.hough_bytes);
  EXPECT_FALSE(r.hough.empty());

  // The paper's method alone (no refinement) is exact on exact features too.
  params.refine = false;
  const EvaluationResult plain = evaluate(models, recognize_features(models, scene.features, camera, params), scene.gt);
  EXPECT_EQ(plain.correct, 20);
  EXPECT_EQ(plain.false_detections, 0);
}

TEST(RecognizeFeatures, ObjectsWithThreeFacesAreLowPeaksAtThePapersThreshold) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  const Camera camera = test_camera();
  SyntheticScene scene = make_scene(models[0], 1, 5, 3, camera);
  // Keep an object seen on exactly three mutually perpendicular faces: 3 votes < 5.
  Rng rng(9);
  Pose X_CO;
  SceneFeatures f;
  do {
    X_CO = make_pose(random_rotation(rng), {0.0, 0.0, 0.8});
    f = SceneFeatures{};
  } while (add_visible_planes(models[0], X_CO, f) != 3);
  RecognitionParams params;
  const RecognitionResult r = recognize_features(models, f, camera, params);
  EXPECT_TRUE(r.detected.empty());
  params.high_threshold = 3;
  const RecognitionResult r3 = recognize_features(models, f, camera, params);
  ASSERT_EQ(r3.detected.size(), 1u);
  EXPECT_LT(mssd(models[0], r3.detected[0].X_WO, camera.X_WC * X_CO), 1e-6);
}

TEST(RecognizeFeatures, TwoVisibleFacesGiveAPossibleObjectNearTheTruth) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  const Camera camera = test_camera();
  SyntheticScene scene = make_scene(models[0], 3, 77, 4, camera);
  const Pose X_hidden = make_pose(rot({0.4, -1.0, 0.3}, 2.2), {0.1, 0.35, 0.85});
  ASSERT_EQ(add_two_visible_planes(models[0], X_hidden, scene.features), 2);
  // The two patches are partly hidden: shorter along their common edge.
  for (std::size_t k = scene.features.planes.size() - 2; k < scene.features.planes.size(); ++k) {
    auto& p = scene.features.planes[k];
    const Eigen::Vector3d edge =
        (scene.features.planes.end()[-2].normal_C.cross(scene.features.planes.end()[-1].normal_C)).normalized();
    double& h = std::abs(p.rect_axis_u_C.dot(edge)) > 0.9 ? p.rect_half_u : p.rect_half_v;
    h *= 0.5;
    p.area *= 0.5;
  }
  scene.gt.push_back({3, 0, camera.X_WC * X_hidden, 0.3});
  RecognitionParams params;
  params.low_threshold = 1;  // one scene pair, one vote
  const RecognitionResult r = recognize_features(models, scene.features, camera, params);
  const EvaluationResult e = evaluate(models, r, scene.gt);
  EXPECT_EQ(e.correct, 3);
  EXPECT_FALSE(e.objects[3].correct);
  EXPECT_TRUE(e.objects[3].covered_by_possible);
  double best = 1e9;
  for (const auto& p : r.possible)
    for (const auto& X : p.X_WO_representatives) best = std::min(best, mssd(models[0], X, camera.X_WC * X_hidden));
  EXPECT_LT(best, 0.1 * models[0].diameter);
  EXPECT_GE(r.stats.low_peaks, 1);
}

TEST(RecognizeFeatures, EmptyFeaturesGiveAnEmptyResult) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  const RecognitionResult r = recognize_features(models, SceneFeatures{}, test_camera(), RecognitionParams{});
  EXPECT_TRUE(r.detected.empty());
  EXPECT_TRUE(r.possible.empty());
  EXPECT_EQ(r.stats.scene_pairs, 0);
  EXPECT_EQ(r.stats.votes, 0);
  EXPECT_EQ(r.stats.votes_pct_of_pairs, 0.0);
}

TEST(RecognizeFeatures, ModelWithOneFeatureIsSkipped) {
  ObjectModel one = make_box_model({0.05, 0.03, 0.02}, false);
  for (std::size_t i = 1; i < one.planes.size(); ++i) one.planes[i].ignore = true;
  one.pairs.clear();
  const std::vector<ObjectModel> models{one, make_l_block_model()};
  const Camera camera = test_camera();
  const SyntheticScene scene = make_scene(models[1], 2, 3, 4, camera);
  const RecognitionResult r = recognize_features(models, scene.features, camera, RecognitionParams{});
  EXPECT_EQ(r.stats.models_skipped, 1);
  ASSERT_EQ(r.detected.size(), 2u);
  for (const auto& d : r.detected) EXPECT_EQ(d.model, 1);
}

TEST(RecognizeFeatures, BinFloorAloneGivesNoDetection) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  SceneFeatures f;
  ScenePlane floor;
  floor.normal_C = -Eigen::Vector3d::UnitZ();
  floor.centroid_C = {0.0, 0.0, 1.0};
  floor.offset = -1.0;
  floor.area = 0.6 * 0.4;
  floor.rect_center_C = floor.centroid_C;
  floor.rect_half_u = 0.3;
  floor.rect_half_v = 0.2;
  f.planes.push_back(floor);
  // A wall of the bin as well: a huge pair at right angles still matches no face by size.
  ScenePlane wall = floor;
  wall.normal_C = Eigen::Vector3d::UnitX() * -1.0;
  wall.centroid_C = {0.3, 0.0, 0.9};
  wall.offset = wall.normal_C.dot(wall.centroid_C);
  wall.rect_center_C = wall.centroid_C;
  wall.rect_axis_u_C = Eigen::Vector3d::UnitY();
  wall.rect_axis_v_C = Eigen::Vector3d::UnitZ();
  f.planes.push_back(wall);
  RecognitionParams params;
  params.max_pair_distance = 1.0;
  const RecognitionResult r = recognize_features(models, f, test_camera(), params);
  EXPECT_TRUE(r.detected.empty());
  EXPECT_TRUE(r.possible.empty());
  EXPECT_EQ(r.stats.votes, 0);
}

TEST(RecognizeFeatures, RejectsOutOfRangeParameters) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  RecognitionParams p;
  p.hough_bin = 0.0;
  EXPECT_THROW(recognize_features(models, SceneFeatures{}, test_camera(), p), InputError);
  p = RecognitionParams{};
  p.low_threshold = 9;
  EXPECT_THROW(recognize_features(models, SceneFeatures{}, test_camera(), p), InputError);
  p = RecognitionParams{};
  p.cluster_radius = -1.0;
  EXPECT_THROW(recognize_features(models, SceneFeatures{}, test_camera(), p), InputError);
}

TEST(Recognize, ImageSizeNotMatchingTheCameraIsAnInputError) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  Camera camera = test_camera();
  camera.intrinsics.width = 64;
  camera.intrinsics.height = 48;
  camera.intrinsics.cx = 31.5;
  camera.intrinsics.cy = 23.5;
  const DepthImage depth(32, 24);
  EXPECT_THROW(recognize(models, depth, camera, RecognitionParams{}), InputError);
  const DepthImage nan_image(64, 48);
  const RecognitionResult r = recognize(models, nan_image, camera, RecognitionParams{});
  EXPECT_TRUE(r.detected.empty());
}

}  // namespace
}  // namespace binpick::recognition
