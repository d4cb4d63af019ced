// Outline test: footprint of the facing samples on a cell grid, then the ring of cells around it.
#include "outline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace binpick::recognition {

namespace {

// cos 60°: a face seen more obliquely than this meets the background along the view ray, where
// "in its plane" says little.
constexpr double kMinFacingCos = 0.5;

struct Cell {
  double z = std::numeric_limits<double>::infinity();  // of the nearest facing sample
  Eigen::Vector3d p_C = Eigen::Vector3d::Zero(), n_C = Eigen::Vector3d::Zero();
  bool head_on = false;  // that sample's face is seen within 60° of head-on
};

}  // namespace

OutlineSupport outline_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth,
                               const CameraIntrinsics& K, double tolerance, int cell_px) {
  OutlineSupport out;
  if (cell_px < 1 || depth.width <= 0 || depth.height <= 0) return out;
  const Eigen::Matrix3d R = X_CO.linear();
  const Eigen::Vector3d t = X_CO.translation();
  const int cols = (depth.width + cell_px - 1) / cell_px, rows = (depth.height + cell_px - 1) / cell_px;
  // The footprint's cells, in a box two cells larger than it on each side (so the ring fits).
  struct Hit {
    int cu, cv;
    double z;
    Eigen::Vector3d p_C, n_C;
    bool head_on;
  };
  std::vector<Hit> hits;
  hits.reserve(samples.p_O.size() / 2);
  int u0 = cols, v0 = rows, u1 = -1, v1 = -1;
  for (std::size_t i = 0; i < samples.p_O.size(); ++i) {
    const Eigen::Vector3d p = R * samples.p_O[i] + t;
    const Eigen::Vector3d n = R * samples.n_O[i];
    const double facing = -n.dot(p);
    if (!(p.z() > 1e-3) || !(facing > 0.0)) continue;
    const double u = K.fx * p.x() / p.z() + K.cx, v = K.fy * p.y() / p.z() + K.cy;
    if (!(u > -0.5 && u < depth.width - 0.5 && v > -0.5 && v < depth.height - 0.5)) continue;
    const int cu = static_cast<int>(std::lround(u)) / cell_px, cv = static_cast<int>(std::lround(v)) / cell_px;
    hits.push_back({cu, cv, p.z(), p, n, facing > kMinFacingCos * p.norm()});
    u0 = std::min(u0, cu), v0 = std::min(v0, cv), u1 = std::max(u1, cu), v1 = std::max(v1, cv);
  }
  if (hits.empty()) return out;
  u0 = std::max(0, u0 - 2), v0 = std::max(0, v0 - 2), u1 = std::min(cols - 1, u1 + 2), v1 = std::min(rows - 1, v1 + 2);
  const int w = u1 - u0 + 1, h = v1 - v0 + 1;
  std::vector<Cell> grid(static_cast<std::size_t>(w) * h);
  std::vector<char> covered(grid.size(), 0);
  for (const Hit& s : hits) {
    const std::size_t k = static_cast<std::size_t>(s.cv - v0) * w + (s.cu - u0);
    covered[k] = 1;
    if (s.z < grid[k].z) grid[k] = {s.z, s.p_C, s.n_C, s.head_on};
  }
  // Cells next to the footprint may still hold the part's own edge (its samples are a spacing
  // apart), so the cells tested are those one further out: beside a neighbour of the footprint.
  const auto at = [&](int cu, int cv) {
    return cu >= 0 && cv >= 0 && cu < w && cv < h ? static_cast<std::size_t>(cv) * w + cu : grid.size();
  };
  std::vector<char> near(grid.size(), 0);
  for (int cv = 0; cv < h; ++cv)
    for (int cu = 0; cu < w; ++cu)
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          if (const std::size_t q = at(cu + du, cv + dv); q < grid.size() && covered[q]) near[at(cu, cv)] = 1;
  for (int cv = 0; cv < h; ++cv)
    for (int cu = 0; cu < w; ++cu) {
      if (near[at(cu, cv)]) continue;
      bool ring = false;
      for (int dv = -1; dv <= 1 && !ring; ++dv)
        for (int du = -1; du <= 1 && !ring; ++du)
          if (const std::size_t q = at(cu + du, cv + dv); q < grid.size() && near[q]) ring = true;
      if (!ring) continue;
      const int pu = std::min(depth.width - 1, (u0 + cu) * cell_px + cell_px / 2);
      const int pv = std::min(depth.height - 1, (v0 + cv) * cell_px + cell_px / 2);
      const float z = depth.depth[static_cast<std::size_t>(pv) * depth.width + pu];
      if (!std::isfinite(z) || z <= 0.0f) continue;
      const Eigen::Vector3d P(z * (pu - K.cx) / K.fx, z * (pv - K.cy) / K.fy, z);
      bool beside = false, continued = false;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          const std::size_t q = at(cu + du, cv + dv);
          if (q >= grid.size() || !covered[q] || !grid[q].head_on) continue;
          beside = true;
          continued |= std::abs(grid[q].n_C.dot(P - grid[q].p_C)) <= tolerance;
        }
      out.tested += beside;
      out.continued += beside && continued;
    }
  return out;
}

}  // namespace binpick::recognition
