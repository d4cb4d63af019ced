// Minimum-area covering rectangle of 2-D points: monotone-chain convex hull, then the rectangle
// flush with each hull edge (the optimum has a side on an edge — Freeman & Shapira).
#include "features_detail.hpp"

#include <algorithm>
#include <limits>

namespace binpick::recognition::detail {

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

Rect2 min_area_rectangle(std::vector<Eigen::Vector2d>& pts) {
  Rect2 best;
  if (pts.empty()) return best;
  std::sort(pts.begin(), pts.end(),
            [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  for (const auto& p : pts) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    const auto& p = pts[i];
    while (k >= t && cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  hull.resize(k > 1 ? k - 1 : k);
  if (hull.size() < 3) {
    // Degenerate (a segment or a point): the segment itself, zero width.
    const Eigen::Vector2d a = pts.front(), b = pts.back();
    best.center = 0.5 * (a + b);
    const double len = (b - a).norm();
    if (len > 0.0) best.axis_u = (b - a) / len;
    best.half_u = 0.5 * len;
    return best;
  }
  double best_area = std::numeric_limits<double>::infinity();
  const std::size_t h = hull.size();
  for (std::size_t i = 0; i < h; ++i) {
    const Eigen::Vector2d edge = hull[(i + 1) % h] - hull[i];
    const double len = edge.norm();
    if (!(len > 0.0)) continue;
    const Eigen::Vector2d a = edge / len, b(-a.y(), a.x());
    double amin = std::numeric_limits<double>::infinity(), amax = -amin, bmin = amin, bmax = -amin;
    for (const auto& p : hull) {
      const double pa = p.dot(a), pb = p.dot(b);
      amin = std::min(amin, pa);
      amax = std::max(amax, pa);
      bmin = std::min(bmin, pb);
      bmax = std::max(bmax, pb);
    }
    const double area = (amax - amin) * (bmax - bmin);
    if (area < best_area) {
      best_area = area;
      best.center = 0.5 * (amin + amax) * a + 0.5 * (bmin + bmax) * b;
      best.axis_u = a;
      best.half_u = 0.5 * (amax - amin);
      best.half_v = 0.5 * (bmax - bmin);
    }
  }
  if (best.half_v > best.half_u) {
    std::swap(best.half_u, best.half_v);
    best.axis_u = Eigen::Vector2d(-best.axis_u.y(), best.axis_u.x());
  }
  return best;
}

}  // namespace binpick::recognition::detail
