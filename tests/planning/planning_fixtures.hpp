// Shared test scenes for the planning tests: a box-shaped casting stand-in and the paper's
// Fig. 16 arrangement (object 1 on top, blocked by the possible object 3; object 2 free).
#pragma once

#include "binpick/core/object_model.hpp"
#include "binpick/core/perception.hpp"

#include <vector>

namespace binpick::planning::testing {

/// 100 x 60 x 40 mm block grasped across its 60 mm width at its centre.
inline ObjectModel block_model() {
  ObjectModel m;
  m.name = "block";
  m.boundary_box.half_extents = Eigen::Vector3d(0.05, 0.03, 0.02);
  GraspPoint g;
  g.contact_a_O = Eigen::Vector3d(0, -0.03, 0);
  g.contact_b_O = Eigen::Vector3d(0, 0.03, 0);
  g.jaw_opening = 0.07;
  m.grasps.push_back(g);
  return m;
}

inline Pose at(double x, double y, double z, double yaw = 0.0) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// Fig. 16: detected 0 = object 1 (top at 0.08 m), detected 1 = object 2 (top at 0.04 m);
/// possible 0 = object 3, hidden beside and below object 1 where its +y finger goes down.
struct Fig16 {
  std::vector<ObjectModel> models{block_model()};
  std::vector<DetectedObject> detected;
  std::vector<PossibleObject> possible;
  std::vector<std::pair<int, Pose>> known;
  Fig16() {
    DetectedObject o1;
    o1.X_WO = at(0.05, 0.0, 0.06);
    DetectedObject o2;
    o2.X_WO = at(-0.10, 0.0, 0.02);
    detected = {o1, o2};
    PossibleObject o3;
    o3.X_WO_representatives = {at(0.05, 0.06, 0.04)};
    possible = {o3};
    known = {{0, o1.X_WO}, {0, o2.X_WO}, {0, o3.X_WO_representatives[0]}};
  }
};

}  // namespace binpick::planning::testing
