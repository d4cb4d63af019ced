// Recognizability: feature pairs classified by the degrees of freedom they fix, and the warnings a
// model gets when recognition's votes cannot pose it.
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/model_recognizability.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace binpick {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

const PairClass* find_class(const Recognizability& r, FeatureType a, FeatureType b, bool parallel) {
  for (const auto& c : r.pair_classes)
    if (c.first == a && c.second == b && c.parallel == parallel) return &c;
  return nullptr;
}

TEST(ModelRecognizability, ACubeIsPosedByItsNonParallelFaces) {
  const Recognizability r = recognizability(extract_model(make_box_mesh({0.02, 0.02, 0.02}), "cube"));
  EXPECT_EQ(r.usable_planes, 6);
  EXPECT_EQ(r.usable_cylinders, 0);
  EXPECT_EQ(r.pairs, 15);
  ASSERT_EQ(r.pair_classes.size(), 2u);
  const PairClass& across = r.pair_classes[0];  // voted classes come first
  EXPECT_EQ(across.name(), "plane-plane, non-parallel");
  EXPECT_EQ(across.count, 12);
  EXPECT_EQ(across.rotations, 3);
  EXPECT_EQ(across.translations, 2) << "free along the faces' common edge direction";
  EXPECT_TRUE(across.voted);
  const PairClass& opposite = r.pair_classes[1];
  EXPECT_EQ(opposite.name(), "plane-plane, parallel");
  EXPECT_EQ(opposite.count, 3);
  EXPECT_EQ(opposite.rotations, 2);
  EXPECT_EQ(opposite.translations, 1);
  EXPECT_FALSE(opposite.voted);
  EXPECT_EQ(r.posing_pairs, 12);
  EXPECT_EQ(r.translations, 3);
  EXPECT_TRUE(r.poseable());
  EXPECT_TRUE(r.warnings.empty());
}

TEST(ModelRecognizability, ThePlateWithOnlyParallelFacesGetsTheWarning) {
  // 60 × 40 × 1.5 mm: the edges are slivers, only the two big faces are features.
  const ObjectModel plate = extract_model(make_box_mesh({0.030, 0.020, 0.00075}), "plate");
  ASSERT_EQ(plate.planes.size(), 2u);
  const Recognizability r = recognizability(plate);
  EXPECT_EQ(r.posing_pairs, 0);
  EXPECT_FALSE(r.poseable());
  EXPECT_THAT(r.warnings, ElementsAre("plate: cannot be posed by pair votes: its 2 usable features (planes and cylinders "
                                      "of at least 2.0 cm²) are all parallel to [0, 0, 1], and a vote needs two "
                                      "directions at least 8.6° apart"));
  // The warning is printed and written with the model.
  EXPECT_THAT(describe_model(plate),
              HasSubstr("  WARNING: plate: cannot be posed by pair votes: its 2 usable features (planes and cylinders of at "
                        "least 2.0 cm²) are all parallel to [0, 0, 1], and a vote needs two directions at least 8.6° apart\n"));
}

TEST(ModelRecognizability, ACylinderWithItsEndFacesIsParallelAboutItsRevolutionAxis) {
  const ObjectModel m = extract_model(make_casting_model().convex_parts.at(0), "prism32");
  const Recognizability r = recognizability(m);
  EXPECT_EQ(r.usable_planes, 2);
  EXPECT_EQ(r.usable_cylinders, 1);
  const PairClass* end_axis = find_class(r, FeatureType::kPlane, FeatureType::kCylinder, true);
  ASSERT_NE(end_axis, nullptr);
  EXPECT_EQ(end_axis->count, 2);
  EXPECT_EQ(end_axis->rotations, 2);
  EXPECT_TRUE(end_axis->about_revolution_axis) << "the free turn is a symmetry";
  EXPECT_EQ(end_axis->translations, 3);
  EXPECT_FALSE(end_axis->voted);
  EXPECT_THAT(r.warnings,
              ElementsAre("prism32: cannot be posed by pair votes: its 3 usable features (planes and cylinders of at least "
                          "2.0 cm²) are all parallel to [1, 0, 0], and a vote needs two directions at least 8.6° apart (the "
                          "turn about it is the part's revolution symmetry, but pair votes skip parallel pairs)"));
}

TEST(ModelRecognizability, ParallelAxesApartFixTheTurnCoaxialOnesDoNot) {
  // A shaft (r 10 mm) with a coaxial bore (r 4 mm) and a parallel pin hole 20 mm off the axis.
  ObjectModel m;
  m.name = "shaft";
  const auto cylinder = [](const Eigen::Vector3d& c, double r, bool convex) {
    CylindricalFeature f;
    f.axis_O = Eigen::Vector3d::UnitZ();
    f.center_O = c;
    f.radius = r;
    f.half_length = 0.02;
    f.area = 2 * M_PI * r * 0.04;
    f.convex = convex;
    return f;
  };
  m.cylinders = {cylinder({0, 0, 0}, 0.010, true), cylinder({0, 0, 0.005}, 0.004, false), cylinder({0.020, 0, 0}, 0.003, false)};
  const Recognizability r = recognizability(m);
  ASSERT_EQ(r.pair_classes.size(), 2u);
  EXPECT_EQ(r.pair_classes[0].name(), "cylinder-cylinder, parallel");
  EXPECT_EQ(r.pair_classes[0].count, 2) << "the pin hole with the shaft and with the bore";
  EXPECT_EQ(r.pair_classes[0].rotations, 3);
  EXPECT_EQ(r.pair_classes[0].translations, 2);
  EXPECT_EQ(r.pair_classes[1].name(), "cylinder-cylinder, coaxial");
  EXPECT_EQ(r.pair_classes[1].count, 1);
  EXPECT_EQ(r.pair_classes[1].rotations, 2);
  EXPECT_FALSE(r.pair_classes[0].voted) << "pair votes skip parallel directions, apart or not";
  EXPECT_EQ(r.posing_pairs, 0);
  EXPECT_EQ(r.translations, 2);
}

TEST(ModelRecognizability, ABarWhoseEndsAreTooSmallLeavesThePositionAlongItFree) {
  // 100 × 12 × 12 mm: the 1.44 cm² ends are below what a range finder's patch can match.
  const ObjectModel bar = extract_model(make_box_mesh({0.050, 0.006, 0.006}), "bar");
  const Recognizability r = recognizability(bar);
  EXPECT_EQ(r.usable_planes, 4);
  EXPECT_EQ(r.small_features, 2);
  EXPECT_EQ(r.posing_pairs, 4);
  EXPECT_EQ(r.translations, 2);
  EXPECT_NEAR(std::abs(r.free_direction_O.x()), 1.0, 1e-9);
  EXPECT_FALSE(r.poseable());
  EXPECT_THAT(r.warnings,
              ElementsAre("bar: no usable feature fixes the position along [1, 0, 0]: pair votes leave it to the covering "
                          "rectangles"));
}

TEST(ModelRecognizability, IgnoredAndMissingFeatures) {
  ObjectModel cube = extract_model(make_box_mesh({0.02, 0.02, 0.02}), "cube");
  for (std::size_t i = 1; i < cube.planes.size(); ++i) cube.planes[i].ignore = true;
  Recognizability r = recognizability(cube);
  EXPECT_EQ(r.ignored_features, 5);
  EXPECT_THAT(r.warnings, ElementsAre("cube: cannot be posed by pair votes: it has one usable feature (planes and cylinders "
                                      "of at least 2.0 cm², not ignored) and a vote needs two"));
  cube.planes[0].ignore = true;
  r = recognizability(cube);
  EXPECT_THAT(r.warnings, ElementsAre("cube: cannot be posed by pair votes: it has no usable feature (planes and cylinders of "
                                      "at least 2.0 cm², not ignored)"));
}

TEST(ModelRecognizability, TheProjectModelsArePoseable) {
  for (const GeneratedModel& g : {make_block_model(), make_casting_model()}) {
    SCOPED_TRACE(g.name);
    const Recognizability r = recognizability(extract_model(g.mesh, g.name));
    EXPECT_TRUE(r.poseable());
    EXPECT_TRUE(r.warnings.empty());
    EXPECT_GT(r.posing_pairs, r.pairs / 2);
  }
}

}  // namespace
}  // namespace binpick
