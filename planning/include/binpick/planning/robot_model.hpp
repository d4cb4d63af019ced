// The robot model used by planning: a serial chain from the base link to the tool flange with
// joint origins, axes and limits and the collision shapes of every link, loaded from URDF.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/gripper.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace binpick::planning {

/// One collision shape of a link, in the link frame L (URDF conventions: a cylinder's axis is z_S).
struct LinkShape {
  enum class Kind { kBox, kCylinder, kSphere, kMesh };
  Kind kind = Kind::kBox;
  Pose X_LS = Pose::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  ///< box
  double radius = 0.0;                                     ///< cylinder, sphere
  double length = 0.0;                                     ///< cylinder (full length)
  std::vector<Eigen::Vector3d> vertices_S;                 ///< mesh, scaled, metres
  std::vector<Eigen::Vector3i> triangles;                  ///< mesh
  std::filesystem::path mesh_file;                         ///< mesh, for messages
};

struct RobotLink {
  std::string name;
  std::vector<LinkShape> shapes;
  /// Box around every shape, in L; half extents zero when the link has no shape.
  OrientedBox bounding_box_L;
};

/// One segment of the chain: the fixed transform from the parent link to the joint frame J and
/// the joint motion about `axis_J` (revolute) or none (fixed). Child link frame = J rotated by q.
struct ChainSegment {
  std::string joint_name;
  bool movable = false;
  Pose X_PJ = Pose::Identity();
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();
  double lower = 0.0;
  double upper = 0.0;
  int child_link = -1;  ///< index into RobotModel::links
};

struct RobotCollisionCache;  // FCL geometry of the link shapes, built in planning/src

/// Immutable robot model. links[0] is the root; segments run from the root to the tip link in
/// order. The flange frame F is fixed to the tip link by X_TipF (z_F out of the flange); the
/// gripper frame G (core/gripper.hpp) is fixed to F by X_FG.
struct RobotModel {
  std::string name;
  std::filesystem::path source;
  std::vector<RobotLink> links;
  std::vector<ChainSegment> segments;
  Pose X_TipF = Pose::Identity();
  Pose X_FG = Pose::Identity();
  std::shared_ptr<const RobotCollisionCache> collision;  ///< built by load_robot_urdf

  [[nodiscard]] int dof() const;
  [[nodiscard]] std::vector<double> lower_limits() const;
  [[nodiscard]] std::vector<double> upper_limits() const;
};

struct UrdfLoadOptions {
  /// Link that carries the flange; empty = "tool0" when present, else the single leaf link.
  std::string tip_link;
  /// Flange frame in the tip link (the MH5 URDF's link_t has its flange normal along x_t).
  Pose X_TipF = Pose::Identity();
  /// package://<name>/ -> folder. A package not listed resolves to an ancestor folder of the URDF
  /// that has the package's name (ROS layout <pkg>/urdf/robot.urdf).
  std::map<std::string, std::filesystem::path> package_dirs;
};

/// Loads a URDF with urdfdom (collision meshes through assimp). Throws InputError naming the file
/// and the joint/link when the XML is malformed, a number is not plain "C" format ("0,5"), a
/// revolute joint lacks <limit lower upper>, the links form a cycle or have several roots, a link
/// has two parents, a mesh file is missing, or no revolute joint lies between root and tip.
RobotModel load_robot_urdf(const std::filesystem::path& urdf, const UrdfLoadOptions& options = {});

/// The project's arm (models/arm/arm.urdf under `source_dir`) with its flange at tool0.
RobotModel load_project_arm(const std::filesystem::path& source_dir);

/// The robot of a scene: `robot_urdf` (PlanningParams::robot_urdf) when set (tool0 or the single leaf as tip, flange =
/// tip frame), else the project's arm under `source_dir`.
RobotModel load_planning_robot(const std::filesystem::path& robot_urdf, const std::filesystem::path& source_dir);

/// X_FG for a gripper mounted flat on the flange: G is the flange frame moved along z_F to the
/// grasp centre, i.e. by the distance from the palm's back face to the grasp centre.
Pose flange_to_gripper(const GripperModel& gripper);

/// Builds the collision geometry when a model was assembled by hand (load_robot_urdf does it).
void build_collision_cache(RobotModel& robot);

}  // namespace binpick::planning
