// What recognition hands to planning (paper §3, Fig. 2): detected objects from high peaks and
// possible objects from low peaks, as poses in the world frame.
#pragma once

#include "binpick/core/geometry.hpp"

#include <vector>

namespace binpick {

/// An object found at a high Hough peak.
struct DetectedObject {
  int model = 0;  ///< index into the model list given to recognition
  Pose X_WO = Pose::Identity();
  int peak_votes = 0;  ///< height of the orientation peak
  int support = 0;     ///< votes in this object's position cluster
  double score = 0.0;  ///< confidence in [0, 1]
};

/// An object that is probably there (low peak with consistent votes): known orientation,
/// position bounded along one line and sampled at representative positions (paper §5).
struct PossibleObject {
  int model = 0;
  std::vector<Pose> X_WO_representatives;
  int peak_votes = 0;
};

}  // namespace binpick
