#include "binpick/planning/kinematics.hpp"
#include "binpick/planning/robot_model.hpp"

#include "binpick/core/error.hpp"
#include "binpick/planning/environment.hpp"
#include "binpick/planning/planner.hpp"
#include "planning_fixtures.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include <unistd.h>

namespace binpick::planning {
namespace {

namespace fs = std::filesystem;

class UrdfFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("binpick_urdf_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
           std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path write(const std::string& body) {
    const fs::path p = dir / "robot.urdf";
    std::ofstream(p) << "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n" << body << "</robot>\n";
    return p;
  }
  std::string error_of(const std::string& body) {
    const fs::path p = write(body);
    try {
      (void)load_robot_urdf(p);
    } catch (const InputError& e) {
      const std::string m = e.what();
      const std::string prefix = p.string() + ": ";
      return m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : "(no file prefix) " + m;
    }
    return "(no error)";
  }
  static std::string joint(const std::string& name, const std::string& parent, const std::string& child,
                           const std::string& extra = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>") {
    return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/>" + extra + "</joint>\n";
  }
  fs::path dir;
};

TEST_F(UrdfFiles, MinimalChainLoads) {
  const fs::path p =
      write("<link name=\"a\"/><link name=\"b\"><collision><geometry><box size=\"0.1 0.2 0.3\"/></geometry></collision></link>" +
            joint("j", "a", "b"));
  const RobotModel r = load_robot_urdf(p);
  EXPECT_EQ(r.dof(), 1);
  ASSERT_EQ(r.links.size(), 2u);
  EXPECT_EQ(r.links[1].name, "b");
  ASSERT_EQ(r.links[1].shapes.size(), 1u);
  EXPECT_TRUE(r.links[1].shapes[0].half_extents.isApprox(Eigen::Vector3d(0.05, 0.1, 0.15)));
  EXPECT_DOUBLE_EQ(r.segments[0].lower, -1.0);
}

TEST_F(UrdfFiles, CycleIsRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>" + joint("j1", "a", "b") + joint("j2", "b", "c") +
                     joint("j3", "c", "b")),
            "the joints form a cycle: b -> c -> b");
}

TEST_F(UrdfFiles, MissingMeshIsRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"><collision><geometry><mesh filename=\"meshes/nope.stl\"/>"
                     "</geometry></collision></link>" +
                     joint("j", "a", "b")),
            "link 'b' <collision>: mesh file '" + (dir / "meshes/nope.stl").string() + "' does not exist");
}

TEST_F(UrdfFiles, UnknownPackageIsRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"><collision><geometry><mesh filename=\"package://nopkg/m.stl\"/>"
                     "</geometry></collision></link>" +
                     joint("j", "a", "b")),
            "link 'b' <collision>: package 'nopkg' of mesh 'package://nopkg/m.stl' is unknown (no such ancestor "
            "folder; pass its folder in package_dirs)");
}

TEST_F(UrdfFiles, RevoluteJointWithoutLimitsIsRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/>" + joint("j", "a", "b", "")),
            "joint 'j' is revolute but has no <limit lower=... upper=...>");
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/>" + joint("j", "a", "b", "<limit effort=\"1\" velocity=\"1\"/>")),
            "joint 'j' is revolute but has no <limit lower=... upper=...>");
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/>" +
                     joint("j", "a", "b", "<limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/>")),
            "joint 'j' <limit>: lower 1 must be below upper -1");
}

TEST_F(UrdfFiles, TwoRootsAreRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>" + joint("j", "a", "b")),
            "several root links ('a', 'c'): a robot needs exactly one");
}

TEST_F(UrdfFiles, TwoParentsAreRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>" + joint("j1", "a", "c") + joint("j2", "b", "c") +
                     joint("j3", "a", "b")),
            "link 'c' is the child of two joints ('j1', 'j2')");
}

TEST_F(UrdfFiles, LocaleFormattedNumbersAreRejected) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/>" +
                     joint("j", "a", "b", "<limit lower=\"-0,5\" upper=\"0,5\" effort=\"1\" velocity=\"1\"/>")),
            "joint 'j' <limit> attribute 'lower': '-0,5' is not 1 number in plain C format (decimal point '.', "
            "spaces between)");
  EXPECT_EQ(
      error_of("<link name=\"a\"/><link name=\"b\"><collision><origin xyz=\"0,1 0 0\"/><geometry><box size=\"0.1 0.1 0.1\"/>"
               "</geometry></collision></link>" +
               joint("j", "a", "b")),
      "link 'b' <collision> <origin> attribute 'xyz': '0,1 0 0' is not 3 numbers in plain C format (decimal "
      "point '.', spaces between)");
}

TEST_F(UrdfFiles, OtherMalformedInputs) {
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/>" + joint("j", "a", "x")), "joint 'j': child link 'x' is not defined");
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"prismatic\"><parent link=\"a\"/>"
                     "<child link=\"b\"/></joint>"),
            "joint 'j': type 'prismatic' is not supported (expected revolute, continuous or fixed)");
  EXPECT_EQ(error_of("<link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/>"
                     "<child link=\"b\"/></joint>"),
            "no revolute joint between root 'a' and tip 'b'");
  const fs::path bad = write("<link name=\"a\"><unclosed></link>");
  try {
    (void)load_robot_urdf(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), bad.string() + ":3: not well-formed XML: Error reading end tag.");
  }
  try {
    (void)load_robot_urdf(dir / "missing.urdf");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "missing.urdf").string() + ": cannot open the URDF file");
  }
}

TEST(ProjectArm, LoadsWithSixJointsAndDatasheetLimits) {
  const RobotModel arm = load_project_arm(BINPICK_SOURCE_DIR);
  EXPECT_EQ(arm.name, "binpick_arm");
  EXPECT_EQ(arm.dof(), 6);
  EXPECT_EQ(arm.links.back().name, "tool0");
  EXPECT_NEAR(arm.upper_limits()[0], 170.0 * M_PI / 180.0, 1e-4);
  EXPECT_NEAR(arm.lower_limits()[4], -125.0 * M_PI / 180.0, 1e-4);
  ASSERT_NE(arm.collision, nullptr);
}

// The real Motoman MH5 description (ROS-Industrial motoman_mh5_support): package:// URIs and
// STL collision meshes through assimp, and IK over the bin with the gripper pointing down.
TEST(Mh5Urdf, LoadsAndReachesTheBinCornersPointingDown) {
  const fs::path pkg = fs::path(BINPICK_SHARED_ASSETS) / "motoman_mh5_support";
  if (!fs::exists(pkg / "urdf" / "mh5.urdf")) GTEST_SKIP() << "no " << pkg;
  UrdfLoadOptions options;
  options.tip_link = "link_t";
  // link_t's flange normal is its +x axis: turn z_F onto it.
  options.X_TipF.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  RobotModel mh5 = load_robot_urdf(pkg / "urdf" / "mh5.urdf", options);
  EXPECT_EQ(mh5.dof(), 6);
  ASSERT_EQ(mh5.links.size(), 7u);
  for (const RobotLink& l : mh5.links) {
    ASSERT_EQ(l.shapes.size(), 1u) << l.name;
    EXPECT_EQ(l.shapes[0].kind, LinkShape::Kind::kMesh);
    EXPECT_GT(l.shapes[0].triangles.size(), 100u) << l.name;
  }
  mh5.X_FG = flange_to_gripper(GripperModel{});
  const Pose X_WB = pose_from_xyz_rpy({0.0, -0.45, 0.0}, {0, 0, 0});
  Pose down = Pose::Identity();
  down.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (const auto& xy : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.2, 0.15), Eigen::Vector2d(-0.2, 0.15),
                         Eigen::Vector2d(0.2, -0.15), Eigen::Vector2d(-0.2, -0.15)}) {
    for (double z : {0.03, 0.25}) {
      Pose X_WG = down;
      X_WG.translation() = Eigen::Vector3d(xy.x(), xy.y(), z);
      const Pose X_BG = X_WB.inverse() * X_WG;
      const auto q = solve_ik_global(mh5, X_BG);
      ASSERT_TRUE(q.has_value()) << xy.transpose() << " z " << z;
      EXPECT_TRUE(within_limits(mh5, *q));
      EXPECT_LT((gripper_pose(mh5, *q).translation() - X_BG.translation()).norm(), 1e-4);
      EXPECT_LT(rotation_angle_between(gripper_pose(mh5, *q).linear(), X_BG.linear()), 1e-4);
    }
  }
  // The paper's Fig. 16 planned with the MH5's mesh links: the same choice as with our arm.
  testing::Fig16 s;
  const Environment env = build_environment(s.models, s.detected, s.possible, Condition::kDetectedPossible, BinParams{});
  const PickPlan plan = plan_pick(s.models, s.detected, env, PlanningParams{}, &mh5);
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.target, 1);
  ASSERT_FALSE(plan.approach.empty());
  EXPECT_EQ(plan.approach.front().q.size(), 6u);
  EXPECT_EQ(plan.approach.front().arm_boxes_W.size(), 7u);
}

}  // namespace
}  // namespace binpick::planning
