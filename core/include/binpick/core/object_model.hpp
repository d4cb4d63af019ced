// The object model (paper §2): planar and cylindrical features for recognition, a boundary box for
// planning, grasp points, symmetries, and the mesh + convex parts for physics and rendering.
// All quantities are in the object frame O (the mesh frame), SI units.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick {

/// A planar face: n·p = offset for points p on the plane (n unit, outward), with the rectangle
/// that covers the face in its plane (the paper's model: "an equation and a rectangle").
struct PlanarFeature {
  Eigen::Vector3d normal_O = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double area = 0.0;  ///< true face area (m²)
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d rect_center_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d rect_axis_u_O = Eigen::Vector3d::UnitX();  ///< unit, in the plane
  Eigen::Vector3d rect_axis_v_O = Eigen::Vector3d::UnitY();  ///< unit, in the plane, n = u × v
  double rect_half_u = 0.0;
  double rect_half_v = 0.0;
  bool ignore = false;  ///< not used for recognition (the paper ignores the base plane)
};

/// A cylindrical surface patch: axis through `center_O` along `axis_O`, radius, half length.
struct CylindricalFeature {
  Eigen::Vector3d axis_O = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d center_O = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double half_length = 0.0;
  double area = 0.0;
  bool convex = true;  ///< outer surface (true) or a bore (false)
  bool ignore = false;
};

enum class FeatureType { kPlane, kCylinder };

/// Reference to a model feature: type and index into planes or cylinders.
struct FeatureRef {
  FeatureType type = FeatureType::kPlane;
  int index = 0;
  friend bool operator==(const FeatureRef&, const FeatureRef&) = default;
};

/// An ordered pair of model features with the angle between their directions (plane normals,
/// cylinder axes), precomputed for voting.
struct FeaturePair {
  FeatureRef first;
  FeatureRef second;
  double angle = 0.0;  ///< rad, in [0, pi]
};

/// How good a synthesized grasp is (grasp_synthesis.hpp states how each term is measured).
struct GraspQuality {
  double score = 0.0;        ///< in [0, 1], higher is better: the mean of the three terms' normalized values
  double com_offset = 0.0;   ///< m, distance of the centre of mass from the grasp axis
  double contact = 0.0;      ///< in [0, 1], share of the finger pads' patch lying flat on the part (the worse side)
  double cone_margin = 0.0;  ///< rad, the friction cone's half angle minus the larger normal-to-axis angle
};

/// A parallel-jaw grasp: the two contact points; the jaw closing axis is their difference.
/// The approach direction is free about the jaw axis unless `approach_O` is non-zero; then the
/// gripper may approach along `approach_O` turned about the jaw axis by at most `approach_range`
/// (0 = exactly `approach_O`), the directions in which its fingers and palm clear the part.
struct GraspPoint {
  Eigen::Vector3d contact_a_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d contact_b_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d approach_O = Eigen::Vector3d::Zero();  ///< zero = any direction ⊥ jaw axis
  double approach_range = 0.0;                           ///< rad in [0, pi], with a non-zero approach_O only
  double jaw_opening = 0.0;                              ///< opening before closing (contact distance + clearance), m
  std::optional<GraspQuality> quality;                   ///< synthesized grasps carry it; hand-written ones need not
  [[nodiscard]] Eigen::Vector3d center_O() const { return 0.5 * (contact_a_O + contact_b_O); }
  [[nodiscard]] Eigen::Vector3d jaw_axis_O() const { return (contact_b_O - contact_a_O).normalized(); }
};

/// Immutable object model. Built by extraction (model_extract.hpp) or read from a model file.
struct ObjectModel {
  std::string name;
  std::filesystem::path source;  ///< the model file (or mesh) it came from, for messages
  TriangleMesh mesh;             ///< metres, object frame
  double mass = 0.1;             ///< kg
  std::vector<PlanarFeature> planes;
  std::vector<CylindricalFeature> cylinders;
  std::vector<FeaturePair> pairs;  ///< all ordered pairs of non-ignored features
  OrientedBox boundary_box;        ///< tight oriented box, X_AB = X_OB
  std::vector<GraspPoint> grasps;
  std::vector<Eigen::Matrix3d> symmetries;                               ///< discrete rotations R_O (identity included)
  Eigen::Vector3d continuous_symmetry_axis_O = Eigen::Vector3d::Zero();  ///< zero when none
  Eigen::Vector3d symmetry_center_O = Eigen::Vector3d::Zero();           ///< symmetries rotate about this point
  std::vector<TriangleMesh> convex_parts;                                ///< for physics; empty = decompose or hull
  double diameter = 0.0;                                                 ///< largest vertex distance (BOP)
};

}  // namespace binpick
