#include "binpick/core/camera.hpp"

#include "binpick/core/error.hpp"

#include <cmath>

namespace binpick {

void CameraIntrinsics::validate(const std::string& where) const {
  require_input(width >= 1 && width <= 16384 && height >= 1 && height <= 16384,
                where + ": image size must be 1..16384 pixels, got " + std::to_string(width) + "x" + std::to_string(height));
  require_input(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0 && fx < 1e6 && fy < 1e6,
                where + ": focal lengths fx, fy must be positive and below 1e6 px, got fx=" + std::to_string(fx) +
                    " fy=" + std::to_string(fy));
  require_input(std::isfinite(cx) && std::isfinite(cy) && cx >= -0.5 && cx <= width - 0.5 && cy >= -0.5 && cy <= height - 0.5,
                where + ": principal point (cx, cy) must lie inside the image, got (" + std::to_string(cx) + ", " +
                    std::to_string(cy) + ")");
}

Pose camera_pose_looking_down(const Eigen::Vector3d& p_WC) {
  Pose X_WC = Pose::Identity();
  // x_C = +x_W, y_C = -y_W, z_C = -z_W: a right-handed frame looking down.
  X_WC.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  X_WC.translation() = p_WC;
  return X_WC;
}

}  // namespace binpick
