// Self-occlusion of a model's surface samples: an orthographic z-buffer of the mesh per direction.
#include "visibility.hpp"

#include "binpick/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace binpick::recognition {

namespace {

// At most this many cells a side: a finer z-buffer than this changes nothing a 4 mm sample sees.
constexpr int kMaxCells = 768;

void basis_for(const Eigen::Vector3d& d, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  int axis = 0;
  d.cwiseAbs().minCoeff(&axis);
  u = d.cross(Eigen::Vector3d::Unit(axis)).normalized();
  v = d.cross(u);
}

}  // namespace

std::vector<Eigen::Vector3d> sphere_directions(int count) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(count));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double a = golden * i;
    out.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return out;
}

std::vector<char> seen_along(const TriangleMesh& mesh, const SurfaceSamples& all, const Eigen::Vector3d& d_O, double cell,
                             double tolerance) {
  const Eigen::Vector3d d = d_O.normalized();
  Eigen::Vector3d u, v;
  basis_for(d, u, v);
  const std::size_t nv = mesh.vertices.size();
  std::vector<double> a(nv), b(nv), h(nv);
  double a_lo = std::numeric_limits<double>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
  for (std::size_t i = 0; i < nv; ++i) {
    a[i] = mesh.vertices[i].dot(u);
    b[i] = mesh.vertices[i].dot(v);
    h[i] = mesh.vertices[i].dot(d);
    a_lo = std::min(a_lo, a[i]);
    a_hi = std::max(a_hi, a[i]);
    b_lo = std::min(b_lo, b[i]);
    b_hi = std::max(b_hi, b[i]);
  }
  std::vector<char> seen(all.p_O.size(), 0);
  if (nv == 0) {
    for (std::size_t s = 0; s < seen.size(); ++s) seen[s] = all.n_O[s].dot(d) > 0.0;
    return seen;
  }
  cell = std::max({cell, (a_hi - a_lo) / (kMaxCells - 2), (b_hi - b_lo) / (kMaxCells - 2)});
  a_lo -= cell;
  b_lo -= cell;
  const int w = static_cast<int>(std::ceil((a_hi - a_lo) / cell)) + 2;
  const int ht = static_cast<int>(std::ceil((b_hi - b_lo) / cell)) + 2;
  std::vector<double> top(static_cast<std::size_t>(w) * ht, -std::numeric_limits<double>::infinity());
  auto at = [&](int x, int y) -> double& { return top[static_cast<std::size_t>(y) * w + x]; };
  auto col = [&](double x) { return std::clamp(static_cast<int>(std::floor((x - a_lo) / cell)), 0, w - 1); };
  auto row = [&](double y) { return std::clamp(static_cast<int>(std::floor((y - b_lo) / cell)), 0, ht - 1); };
  for (std::size_t i = 0; i < nv; ++i) at(col(a[i]), row(b[i])) = std::max(at(col(a[i]), row(b[i])), h[i]);
  for (const auto& tri : mesh.triangles) {
    const int i0 = tri[0], i1 = tri[1], i2 = tri[2];
    const double ax = a[i0], ay = b[i0], bx = a[i1], by = b[i1], cx = a[i2], cy = b[i2];
    const double area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    if (std::abs(area) < 1e-18) continue;
    const int x0 = col(std::min({ax, bx, cx})), x1 = col(std::max({ax, bx, cx}));
    const int y0 = row(std::min({ay, by, cy})), y1 = row(std::max({ay, by, cy}));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = a_lo + (x + 0.5) * cell, py = b_lo + (y + 0.5) * cell;
        const double w0 = ((bx - px) * (cy - py) - (cx - px) * (by - py)) / area;
        const double w1 = ((cx - px) * (ay - py) - (ax - px) * (cy - py)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        at(x, y) = std::max(at(x, y), w0 * h[i0] + w1 * h[i1] + w2 * h[i2]);
      }
  }
  for (std::size_t s = 0; s < seen.size(); ++s) {
    const double c = all.n_O[s].dot(d);
    if (c <= 0.0) continue;
    const Eigen::Vector3d& p = all.p_O[s];
    // A slanted surface rises across a cell by cell·tan(angle): its own samples stay seen.
    const double slope = std::sqrt(std::max(0.0, 1.0 - c * c)) / std::max(c, 0.25);
    const double tol = std::min(tolerance + cell * slope, 4.0 * tolerance);
    seen[s] = p.dot(d) >= at(col(p.dot(u)), row(p.dot(v))) - tol;
  }
  return seen;
}

ViewSamples::ViewSamples(const TriangleMesh& mesh, const SurfaceSamples& all, int directions, double cell, double tolerance) {
  require_input(directions >= 6 && directions <= 4096, "view samples: expected 6..4096 directions");
  directions_ = sphere_directions(directions);
  sets_.reserve(directions_.size());
  for (const Eigen::Vector3d& d : directions_) {
    const std::vector<char> seen = seen_along(mesh, all, d, cell, tolerance);
    SurfaceSamples s;
    s.spacing = all.spacing;
    for (std::size_t i = 0; i < seen.size(); ++i)
      if (seen[i]) {
        s.p_O.push_back(all.p_O[i]);
        s.n_O.push_back(all.n_O[i]);
      }
    group_samples(s);
    sets_.push_back(std::move(s));
  }
  table_.resize(6 * kCubeCells * kCubeCells);
  for (int face = 0; face < 6; ++face)
    for (int i = 0; i < kCubeCells; ++i)
      for (int j = 0; j < kCubeCells; ++j) {
        const int axis = face / 2;
        Eigen::Vector3d c;
        c[axis] = face % 2 ? -1.0 : 1.0;
        c[(axis + 1) % 3] = -1.0 + (2.0 * i + 1.0) / kCubeCells;
        c[(axis + 2) % 3] = -1.0 + (2.0 * j + 1.0) / kCubeCells;
        c.normalize();
        int best = 0;
        double best_dot = -2.0;
        for (std::size_t k = 0; k < directions_.size(); ++k)
          if (directions_[k].dot(c) > best_dot) {
            best_dot = directions_[k].dot(c);
            best = static_cast<int>(k);
          }
        table_[(static_cast<std::size_t>(face) * kCubeCells + i) * kCubeCells + j] = static_cast<std::uint16_t>(best);
      }
}

std::size_t ViewSamples::cube_index(const Eigen::Vector3d& d) {
  int axis = 0;
  d.cwiseAbs().maxCoeff(&axis);
  const double m = std::abs(d[axis]);
  if (!(m > 0.0)) return 0;  // no direction (or NaN): any entry will do
  const int face = 2 * axis + (d[axis] < 0.0 ? 1 : 0);
  auto cell = [&](double s) { return std::clamp(static_cast<int>((s / m + 1.0) * 0.5 * kCubeCells), 0, kCubeCells - 1); };
  const int i = cell(d[(axis + 1) % 3]), j = cell(d[(axis + 2) % 3]);
  return (static_cast<std::size_t>(face) * kCubeCells + i) * kCubeCells + j;
}

int ViewSamples::nearest(const Eigen::Vector3d& d_O) const { return table_[cube_index(d_O)]; }

Eigen::Vector3d ViewSamples::view_direction(const Pose& X_CO, const Eigen::Vector3d& centre_O) {
  const Eigen::Vector3d towards_camera_C = -(X_CO * centre_O);
  return X_CO.linear().transpose() * towards_camera_C;
}

}  // namespace binpick::recognition
