// Grasp synthesis: exact antipodal pairs on a box, nothing (and a warning) for a part wider than
// the jaws, approaches that avoid the part itself, the casting's hand-written grasp found again,
// symmetric grasps reduced to one, and grasps on every T-LESS part in ../shared/assets.
#include "binpick/core/grasp_synthesis.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/model_extract.hpp"
#include "binpick/core/model_io.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace binpick {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

double width(const GraspPoint& g) { return (g.contact_b_O - g.contact_a_O).norm(); }

// Angle between the grasp's jaw axis and `axis`, sign-free.
double axis_angle(const GraspPoint& g, const Eigen::Vector3d& axis) {
  return std::acos(std::min(1.0, std::abs(g.jaw_axis_O().dot(axis.normalized()))));
}

// Contacts within `tol` of {p, q} in either order.
bool contacts_near(const GraspPoint& g, const Eigen::Vector3d& p, const Eigen::Vector3d& q, double tol) {
  return ((g.contact_a_O - p).norm() <= tol && (g.contact_b_O - q).norm() <= tol) ||
         ((g.contact_a_O - q).norm() <= tol && (g.contact_b_O - p).norm() <= tol);
}

ObjectModel box_model(const Eigen::Vector3d& half, const std::string& name) { return extract_model(make_box_mesh(half), name); }

TEST(GraspSynthesis, BoxGivesItsThreeFaceCentrePairsFirstAndOnlyAxisAlignedPairs) {
  const Eigen::Vector3d half(0.02, 0.015, 0.012);  // 40 x 30 x 24 mm: every face wider than a finger
  const ObjectModel box = box_model(half, "box");
  const GraspSynthesis result = synthesize_grasps(box, GripperModel{});
  ASSERT_GE(result.grasps.size(), 3u);
  EXPECT_TRUE(result.warning.empty());
  // The three pairs of opposite face centres, each through the centre of mass, flat on both
  // sides and with the normals on the axis: a perfect score, first.
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * half[k];
    int found = -1;
    for (int i = 0; i < 3; ++i)
      if (contacts_near(result.grasps[static_cast<std::size_t>(i)], -e, e, 1e-9)) found = i;
    ASSERT_GE(found, 0) << "face centres on axis " << k;
    const GraspPoint& g = result.grasps[static_cast<std::size_t>(found)];
    EXPECT_NEAR(g.jaw_opening, 2 * half[k] + 0.01, 1e-12);
    ASSERT_TRUE(g.quality);
    EXPECT_NEAR(g.quality->score, 1.0, 1e-12);
    EXPECT_NEAR(g.quality->com_offset, 0.0, 1e-12);
    EXPECT_NEAR(g.quality->contact, 1.0, 1e-12);
    EXPECT_NEAR(g.quality->cone_margin, std::atan(0.5), 1e-12);
    EXPECT_EQ(g.approach_O, Eigen::Vector3d::Zero()) << "a convex box is clear from every side";
  }
  for (const GraspPoint& g : result.grasps) {
    // Only opposite faces are antipodal: the axis is a box axis and the width that axis's size.
    int k = 0;
    g.jaw_axis_O().cwiseAbs().maxCoeff(&k);
    EXPECT_NEAR(axis_angle(g, Eigen::Vector3d::Unit(k)), 0.0, 1e-9);
    EXPECT_NEAR(width(g), 2 * half[k], 1e-9);
    EXPECT_NEAR(std::abs(g.contact_a_O[k]), half[k], 1e-9);
    ASSERT_TRUE(g.quality);
    EXPECT_LE(g.quality->score, 1.0);
  }
  for (std::size_t i = 1; i < result.grasps.size(); ++i)
    EXPECT_GE(result.grasps[i - 1].quality->score, result.grasps[i].quality->score) << "best first";
}

TEST(GraspSynthesis, SameModelSameGrasps) {
  const ObjectModel box = box_model({0.03, 0.02, 0.012}, "box");
  const GraspSynthesis a = synthesize_grasps(box, GripperModel{}), b = synthesize_grasps(box, GripperModel{});
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (std::size_t i = 0; i < a.grasps.size(); ++i) {
    EXPECT_EQ(a.grasps[i].contact_a_O, b.grasps[i].contact_a_O);
    EXPECT_EQ(a.grasps[i].contact_b_O, b.grasps[i].contact_b_O);
    EXPECT_EQ(a.grasps[i].approach_O, b.grasps[i].approach_O);
    EXPECT_EQ(a.grasps[i].quality->score, b.grasps[i].quality->score);
  }
}

TEST(GraspSynthesis, PartWiderThanTheJawsGivesNoneAndSaysWhy) {
  const ObjectModel wide = box_model({0.10, 0.09, 0.085}, "wide");        // 200 x 180 x 170 mm
  const GraspSynthesis result = synthesize_grasps(wide, GripperModel{});  // opens to 160 mm
  EXPECT_TRUE(result.grasps.empty());
  EXPECT_GT(result.stats.antipodal, 0);
  EXPECT_EQ(result.stats.within_opening, 0);
  EXPECT_EQ(result.warning,
            "wide: no grasp synthesized: the part is too wide for the jaws: its narrowest antipodal contact pair is 170.0 mm "
            "apart, which with the clearance of 10.0 mm needs an opening of 180.0 mm; the gripper opens to 160.0 mm");
  // A wider gripper takes it across its narrowest side.
  GripperModel big;
  big.max_opening = 0.18;
  const GraspSynthesis ok = synthesize_grasps(wide, big);
  ASSERT_FALSE(ok.grasps.empty());
  for (const GraspPoint& g : ok.grasps) EXPECT_NEAR(width(g), 0.17, 1e-9);
}

// A 10 mm square post standing 0.5 mm above a 60 x 60 mm plate: across the post the fingers may
// come from above or the sides, never from below through the plate.
TEST(GraspSynthesis, ApproachesThroughThePartItselfAreExcluded) {
  TriangleMesh mesh = make_box_mesh({0.03, 0.03, 0.005});
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(0, 0, 0.0055 + 0.025);
  mesh.append(make_box_mesh({0.005, 0.005, 0.025}).transformed(X));  // z from 5.5 to 55.5 mm
  const ObjectModel model = extract_model(mesh, "post");
  const GraspSynthesis result = synthesize_grasps(model, GripperModel{});
  int across_post = 0;
  for (const GraspPoint& g : result.grasps) {
    if (!(width(g) < 0.0101 && g.center_O().z() > 0.02)) continue;
    ++across_post;
    EXPECT_LT(std::abs(g.jaw_axis_O().z()), 1e-9) << "horizontal across the post";
    ASSERT_GT(g.approach_O.norm(), 0.5) << "not every approach is clear";
    const double from_down = std::acos(std::clamp(g.approach_O.dot(-Eigen::Vector3d::UnitZ()), -1.0, 1.0));
    const double from_up = std::acos(std::clamp(g.approach_O.dot(Eigen::Vector3d::UnitZ()), -1.0, 1.0));
    EXPECT_LE(from_down, g.approach_range + 1e-9) << "moving down onto the post is allowed";
    EXPECT_GT(from_up, g.approach_range) << "coming up through the plate is not";
  }
  EXPECT_GE(across_post, 1);
}

TEST(GraspSynthesis, SymmetricImagesAreOneGrasp) {
  ObjectModel box = box_model({0.025, 0.015, 0.01}, "box");
  ASSERT_EQ(box.symmetries.size(), 4u) << "a box: identity and three half turns";
  const GraspSynthesis reduced = synthesize_grasps(box, GripperModel{});
  const Eigen::Vector3d c = box.symmetry_center_O;
  for (std::size_t i = 0; i < reduced.grasps.size(); ++i)
    for (std::size_t j = i + 1; j < reduced.grasps.size(); ++j)
      for (const Eigen::Matrix3d& R : box.symmetries) {
        const GraspPoint& g = reduced.grasps[j];
        EXPECT_FALSE(contacts_near(reduced.grasps[i], R * (g.contact_a_O - c) + c, R * (g.contact_b_O - c) + c, 1e-3))
            << "grasps " << i << " and " << j << " are images of each other";
      }
  box.symmetries.clear();
  EXPECT_GT(synthesize_grasps(box, GripperModel{}).grasps.size(), reduced.grasps.size());
}

// A closed 64-sided prism, r = 15 mm, 60 mm long along z.
TriangleMesh cylinder_mesh() {
  constexpr int n = 64;
  TriangleMesh m;
  for (int k = 0; k < n; ++k)
    for (const double z : {-0.03, 0.03})
      m.vertices.emplace_back(0.015 * std::cos(2 * M_PI * k / n), 0.015 * std::sin(2 * M_PI * k / n), z);
  m.vertices.emplace_back(0, 0, -0.03);
  m.vertices.emplace_back(0, 0, 0.03);
  const int bottom = 2 * n, top = 2 * n + 1;
  for (int k = 0; k < n; ++k) {
    const int a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % n), b1 = b0 + 1;
    m.triangles.emplace_back(a0, b0, b1);
    m.triangles.emplace_back(a0, b1, a1);
    m.triangles.emplace_back(bottom, b0, a0);
    m.triangles.emplace_back(top, a1, b1);
  }
  return m;
}

TEST(GraspSynthesis, RevolutionAxisKeepsOneGraspAcrossTheDiameter) {
  ObjectModel model = extract_model(cylinder_mesh(), "cylinder");
  ASSERT_TRUE(model.mesh.is_watertight());
  ASSERT_TRUE(model.continuous_symmetry_axis_O.norm() > 0 || model.symmetries.size() >= 64) << "a revolution solid";
  const auto across_middle = [](const GraspSynthesis& r) {
    int count = 0;
    for (const GraspPoint& g : r.grasps)
      if (std::abs(g.jaw_axis_O().z()) < 0.01 && std::abs(g.center_O().z()) < 0.005) ++count;
    return count;
  };
  const GraspSynthesis reduced = synthesize_grasps(model, GripperModel{});
  EXPECT_EQ(across_middle(reduced), 1) << describe_grasps(reduced.grasps, 30);
  model.continuous_symmetry_axis_O.setZero();
  model.symmetries.clear();
  EXPECT_GT(across_middle(synthesize_grasps(model, GripperModel{})), 1) << "without the symmetry: one per 15 deg of axis";
}

TEST(GraspSynthesis, CastingFindsTheHandWrittenGraspAtTheCylinderEnds) {
  const ObjectModel casting = load_model(fs::path(BINPICK_SOURCE_DIR) / "models/casting/casting.yaml");
  // The paper's grasp (§8: "the two ends of the large cylinder shape"), as written by hand.
  const GraspPoint hand = make_casting_model().spec.grasps.at(0);
  const GraspSynthesis result = synthesize_grasps(casting, GripperModel{});
  int found = -1;
  for (std::size_t i = 0; i < result.grasps.size() && found < 0; ++i) {
    const GraspPoint& g = result.grasps[i];
    if (contacts_near(g, hand.contact_a_O, hand.contact_b_O, 0.002) && axis_angle(g, hand.jaw_axis_O()) <= 5.0 * M_PI / 180)
      found = static_cast<int>(i);
  }
  ASSERT_GE(found, 0) << describe_grasps(result.grasps, 100);
  std::printf("  casting: %zu grasps, the hand-written one is g%d (score %.3f); best %.3f\n", result.grasps.size(), found,
              result.grasps[static_cast<std::size_t>(found)].quality->score, result.grasps[0].quality->score);
  // Its end faces are flat and the cylinder is clear of the fingers from every side.
  EXPECT_NEAR(result.grasps[static_cast<std::size_t>(found)].quality->contact, 1.0, 1e-12);
  EXPECT_NEAR(result.grasps[static_cast<std::size_t>(found)].jaw_opening, hand.jaw_opening, 1e-6);
}

TEST(GraspSynthesis, BadParametersNameThemselves) {
  const ObjectModel box = box_model({0.02, 0.015, 0.01}, "box");
  GraspSynthesisParams p;
  p.friction = 0;
  EXPECT_THAT([&] { synthesize_grasps(box, GripperModel{}, p); },
              ::testing::ThrowsMessage<InputError>("grasp synthesis: friction must be in (0, 10], got 0"));
  p = {};
  p.approach_samples = 2;
  EXPECT_THAT([&] { synthesize_grasps(box, GripperModel{}, p); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("approach_samples must be in [4, 360], got 2")));
  GripperModel g;
  g.finger_reach = 0.08;  // longer than the 70 mm finger
  EXPECT_THAT([&] { synthesize_grasps(box, g); }, ::testing::ThrowsMessage<InputError>(HasSubstr("finger_reach")));
}

TEST(GraspSynthesis, EveryTlessPartGetsAtLeastFourGrasps) {
  const fs::path dir = fs::path(BINPICK_SHARED_ASSETS) / "tless_subset";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not present";
  for (const char* id : {"obj_04", "obj_05", "obj_06", "obj_08", "obj_09", "obj_13", "obj_19"}) {
    SCOPED_TRACE(id);
    const ObjectModel model = extract_model(load_mesh(dir / (std::string(id) + ".stl"), 0.001), id);
    const GraspSynthesis result = synthesize_grasps(model, GripperModel{});
    std::printf("  %s: %zu triangles, %zu grasps (best %.3f), %d antipodal, %d evaluated, %d clear, %.2f s\n", id,
                model.mesh.triangles.size(), result.grasps.size(), result.grasps.empty() ? 0.0 : result.grasps[0].quality->score,
                result.stats.antipodal, result.stats.evaluated, result.stats.clear, result.stats.seconds);
    EXPECT_GE(result.grasps.size(), 4u) << result.warning;
    for (const GraspPoint& g : result.grasps) {
      EXPECT_LE(g.jaw_opening, GripperModel{}.max_opening);
      EXPECT_GE(width(g), 0.002);
    }
  }
}

}  // namespace
}  // namespace binpick
