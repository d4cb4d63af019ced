// Evaluation against ground truth: MSSD with symmetries, matching, recall/precision, PR curve,
// coverage of undetected objects by possible objects.
#include "binpick/recognition/evaluate.hpp"

#include "binpick/core/error.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

TEST(Mssd, ZeroForTheTruthAndForASymmetricPose) {
  const ObjectModel box = make_box_model({0.05, 0.03, 0.02}, true);
  const Pose X = make_pose(rot({1, 2, 3}, 0.7), {0.1, 0.2, 0.3});
  EXPECT_LT(mssd(box, X, X), 1e-12);
  const Pose X_sym = make_pose(X.linear() * rot({0, 0, 1}, M_PI), X.translation());
  EXPECT_LT(mssd(box, X_sym, X), 1e-9);
  EXPECT_LT(symmetric_rotation_error(box, X_sym.linear(), X.linear()), 1e-6);
  // Without the declared symmetry the half turn moves the corners by twice their x-y reach.
  const ObjectModel plain = make_box_model({0.05, 0.03, 0.02}, false);
  EXPECT_NEAR(mssd(plain, X_sym, X), 2.0 * std::hypot(0.05, 0.03), 1e-9);
  // A translation error moves every vertex by the same amount.
  Pose X_t = X;
  X_t.translation() += Eigen::Vector3d(0.003, -0.004, 0.0);
  EXPECT_NEAR(mssd(box, X_t, X), 0.005, 1e-12);
}

RecognitionResult detections(const std::vector<Pose>& poses, const std::vector<int>& peak_votes) {
  RecognitionResult r;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    DetectedObject d;
    d.X_WO = poses[i];
    d.peak_votes = peak_votes[i];
    d.support = peak_votes[i];
    d.score = static_cast<double>(peak_votes[i]) / (peak_votes[i] + 2.0);
    r.detected.push_back(d);
  }
  return r;
}

TEST(Evaluate, CountsCorrectAndFalseDetectionsAndTheCurve) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  const double d = models[0].diameter;
  std::vector<GroundTruthObject> gt;
  for (int i = 0; i < 4; ++i) gt.push_back({i, 0, make_pose(rot({0, 0, 1}, 0.3 * i), {0.2 * i, 0.0, 0.05}), i == 3 ? 0.2 : 0.9});
  Pose near0 = gt[0].X_WO;
  near0.translation() += Eigen::Vector3d(0.05 * d, 0, 0);  // within 0.1 d
  Pose off1 = gt[1].X_WO;
  off1.translation() += Eigen::Vector3d(0.2 * d, 0, 0);  // a false detection
  const RecognitionResult r = detections({near0, off1, gt[2].X_WO, gt[2].X_WO}, {9, 7, 5, 3});
  const EvaluationResult e = evaluate(models, r, gt);
  EXPECT_EQ(e.detections, 4);
  EXPECT_EQ(e.correct, 2);  // objects 0 and 2; the duplicate on object 2 is false
  EXPECT_EQ(e.false_detections, 2);
  EXPECT_DOUBLE_EQ(e.precision, 0.5);
  EXPECT_DOUBLE_EQ(e.recall_all, 0.5);
  EXPECT_EQ(e.visible_objects, 3);
  EXPECT_DOUBLE_EQ(e.recall_visible, 2.0 / 3.0);
  EXPECT_TRUE(e.objects[0].correct);
  EXPECT_NEAR(e.objects[0].translation_error, 0.05 * d, 1e-12);
  EXPECT_FALSE(e.objects[1].correct);
  EXPECT_NEAR(e.objects[1].mssd_relative, 0.2, 1e-9);
  ASSERT_EQ(e.pr_curve.size(), 7u);  // thresholds 3..9
  EXPECT_EQ(e.pr_curve.front().peak_threshold, 3);
  EXPECT_DOUBLE_EQ(e.pr_curve.front().precision, 0.5);
  const auto& at6 = e.pr_curve[3];
  EXPECT_EQ(at6.peak_threshold, 6);
  EXPECT_EQ(at6.detections, 2);
  EXPECT_EQ(at6.correct, 1);
  EXPECT_DOUBLE_EQ(at6.recall, 1.0 / 3.0);
  // A looser criterion accepts the 0.2 d detection.
  EXPECT_EQ(evaluate(models, r, gt, EvaluationParams{0.25, 0.5, 0.01}).correct, 3);
}

TEST(Evaluate, PossibleObjectsCoverUndetectedObjects) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  std::vector<GroundTruthObject> gt{{0, 0, make_pose(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.05}), 0.3},
                                    {1, 0, make_pose(Eigen::Matrix3d::Identity(), {0.5, 0.0, 0.05}), 0.3}};
  RecognitionResult r;
  PossibleObject p;
  p.X_WO_representatives = {make_pose(Eigen::Matrix3d::Identity(), {0.03, 0.0, 0.05}),
                            make_pose(Eigen::Matrix3d::Identity(), {0.3, 0.0, 0.05})};
  r.possible.push_back(p);
  const EvaluationResult e = evaluate(models, r, gt);
  EXPECT_EQ(e.undetected, 2);
  EXPECT_EQ(e.undetected_covered, 1);
  EXPECT_TRUE(e.objects[0].covered_by_possible);
  EXPECT_FALSE(e.objects[1].covered_by_possible);
  EXPECT_DOUBLE_EQ(e.undetected_covered_fraction, 0.5);
  EXPECT_DOUBLE_EQ(e.precision, 1.0);  // no detection, nothing false
}

TEST(Evaluate, SeveralModelsAreCountedPerModel) {
  const std::vector<ObjectModel> models{make_l_block_model(), make_box_model({0.05, 0.03, 0.02}, false)};
  const std::vector<GroundTruthObject> gt{{0, 0, make_pose(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.05}), 0.9},
                                          {1, 0, make_pose(rot({0, 0, 1}, 0.5), {0.3, 0.0, 0.05}), 0.9},
                                          {2, 1, make_pose(Eigen::Matrix3d::Identity(), {-0.3, 0.0, 0.05}), 0.9}};
  RecognitionResult r = detections({gt[0].X_WO, gt[1].X_WO, gt[2].X_WO}, {9, 8, 7});
  r.detected[1].model = 1;  // a box where an L-block lies: the right pose of the wrong model is false
  r.detected[2].model = 1;
  const EvaluationResult e = evaluate(models, r, gt);
  EXPECT_EQ(e.correct, 2);
  EXPECT_EQ(e.false_detections, 1);
  ASSERT_EQ(e.per_model.size(), 2u);
  const ModelEvaluation& l = e.per_model[0];
  EXPECT_EQ(l.detections, 1);
  EXPECT_EQ(l.correct, 1);
  EXPECT_EQ(l.false_detections, 0);
  EXPECT_EQ(l.objects, 2);
  EXPECT_EQ(l.visible_correct, 1);
  EXPECT_DOUBLE_EQ(l.recall_visible, 0.5);
  EXPECT_DOUBLE_EQ(l.precision, 1.0);
  const ModelEvaluation& b = e.per_model[1];
  EXPECT_EQ(b.detections, 2);
  EXPECT_EQ(b.correct, 1);
  EXPECT_EQ(b.false_detections, 1);
  EXPECT_EQ(b.visible_objects, 1);
  EXPECT_DOUBLE_EQ(b.recall_visible, 1.0);
  EXPECT_DOUBLE_EQ(b.precision, 0.5);
  EXPECT_EQ(l.detections + b.detections, e.detections);
  EXPECT_EQ(l.visible_objects + b.visible_objects, e.visible_objects);
}

TEST(Evaluate, ModelIndexOutOfRangeIsAnInputError) {
  const std::vector<ObjectModel> models{make_l_block_model()};
  std::vector<GroundTruthObject> gt{{7, 3, Pose::Identity(), 1.0}};
  EXPECT_THROW(evaluate(models, RecognitionResult{}, gt), InputError);
}

}  // namespace
}  // namespace binpick::recognition
