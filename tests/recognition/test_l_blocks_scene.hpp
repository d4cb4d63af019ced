// A ray-cast scene for single-face recognition tests: four L-blocks (testing::make_l_block_model)
// lying on their side on the floor, each showing the camera one L face, with their ground truth.
#pragma once

#include "binpick/recognition/evaluate.hpp"

#include "test_features_raycast.hpp"
#include "test_recognize_fixtures.hpp"

#include <cmath>
#include <vector>

namespace binpick::recognition::testing {

struct LBlocksOnSide {
  test::RaycastScene scene;
  std::vector<GroundTruthObject> truth;
};

inline LBlocksOnSide l_blocks_on_side() {
  LBlocksOnSide s;
  s.scene.planes.push_back({Eigen::Vector3d::UnitZ(), 1.0});
  for (int i = 0; i < 4; ++i) {
    // Object -y (the front L face) towards the camera, turned about the view axis.
    const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), 0.4 + 1.3 * i) * rot(Eigen::Vector3d::UnitX(), M_PI / 2);
    const Eigen::Vector3d c(-0.15 + 0.3 * (i % 2), -0.1 + 0.2 * (i / 2), 0.97);
    const Pose X_CO = make_pose(R, c);
    s.scene.boxes.push_back({R, X_CO * Eigen::Vector3d(-0.03, 0, 0.005), Eigen::Vector3d(0.02, 0.03, 0.025)});
    s.scene.boxes.push_back({R, X_CO * Eigen::Vector3d(0.02, 0, -0.01), Eigen::Vector3d(0.03, 0.03, 0.01)});
    s.truth.push_back({i, 0, X_CO, 1.0});
  }
  return s;
}

}  // namespace binpick::recognition::testing
