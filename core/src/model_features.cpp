// Planar-face clustering, cylinder fitting, covering rectangles and the pair table.
#include "binpick/core/model_extract.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace binpick {
namespace {

// Collinear or zero-area: twice the area is tiny against the longest edge squared.
bool is_degenerate(const TriangleMesh& m, std::size_t t) {
  const auto& f = m.triangles[t];
  const Eigen::Vector3d a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
  const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  return longest2 <= 0.0 || (b - a).cross(c - a).norm() <= 1e-9 * longest2;
}

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

struct Region {
  std::vector<int> tris;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double area = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

// Circle through projected points by the algebraic (Kåsa) least-squares fit.
bool fit_circle(const std::vector<Eigen::Vector2d>& q, Eigen::Vector2d& center, double& radius) {
  if (q.size() < 3) return false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : q) mean += p;
  mean /= static_cast<double>(q.size());
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p0 : q) {
    const Eigen::Vector2d p = p0 - mean;
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    const double rhs = -(p.squaredNorm());
    A += row * row.transpose();
    b += row * rhs;
  }
  const Eigen::Vector3d s = A.ldlt().solve(b);
  if (!s.allFinite()) return false;
  const Eigen::Vector2d c(-0.5 * s.x(), -0.5 * s.y());
  const double r2 = c.squaredNorm() - s.z();
  if (!(r2 > 0)) return false;
  center = c + mean;
  radius = std::sqrt(r2);
  return true;
}

Eigen::Vector3d canonical_axis(Eigen::Vector3d a) {
  int k = 0;
  a.cwiseAbs().maxCoeff(&k);
  return a[k] < 0 ? Eigen::Vector3d(-a) : a;
}

// Angular span of directions given as angles about an axis: 2π minus the largest gap between them.
double angular_span(std::vector<double> ang) {
  if (ang.empty()) return 0.0;
  std::sort(ang.begin(), ang.end());
  double gap = 2 * M_PI - (ang.back() - ang.front());
  for (std::size_t i = 1; i < ang.size(); ++i) gap = std::max(gap, ang[i] - ang[i - 1]);
  return 2 * M_PI - gap;
}

// Regions binned by their normal in cells of `angle` (the chord between two unit normals is at
// most their angle), so the regions whose normal is within `angle` of a given one are found in
// the 27 cells around it, in the order the regions were given.
class NormalGrid {
 public:
  template <class NormalOf>
  NormalGrid(const std::vector<int>& ids, NormalOf&& normal_of, double angle) : cell_(std::max(angle, 1e-3)) {
    for (int id : ids) rank_.resize(std::max<std::size_t>(rank_.size(), static_cast<std::size_t>(id) + 1), -1);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      rank_[ids[i]] = static_cast<int>(i);
      cells_[key(cell_of(normal_of(ids[i])))].push_back(ids[i]);
    }
  }
  [[nodiscard]] std::vector<int> near(const Eigen::Vector3d& n) const {
    std::vector<int> out;
    const Eigen::Vector3i c = cell_of(n);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
        }
    std::sort(out.begin(), out.end(), [&](int a, int b) { return rank_[a] < rank_[b]; });
    return out;
  }

 private:
  [[nodiscard]] Eigen::Vector3i cell_of(const Eigen::Vector3d& n) const {
    return {static_cast<int>(std::floor(n.x() / cell_)), static_cast<int>(std::floor(n.y() / cell_)),
            static_cast<int>(std::floor(n.z() / cell_))};
  }
  static std::uint64_t key(const Eigen::Vector3i& c) {
    const auto u = [](int v) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(v + (1 << 20))) & 0x1FFFFF; };
    return (u(c.x()) << 42) | (u(c.y()) << 21) | u(c.z());
  }
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
  std::vector<int> rank_;  // position of each id in the order given
};

// A region's boundary (edges used by one of its triangles only) projected into a plane.
struct Outline {
  std::vector<Eigen::Vector2d> from, to;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = Eigen::Vector2d::Constant(-1e300);
};

Outline region_outline(const TriangleMesh& mesh, const std::vector<int>& tris, const Eigen::Vector3d& e1,
                       const Eigen::Vector3d& e2) {
  std::unordered_map<std::uint64_t, int> uses;
  for (int t : tris)
    for (int k = 0; k < 3; ++k) ++uses[edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3])];
  Outline o;
  auto project = [&](int v) { return Eigen::Vector2d(mesh.vertices[v].dot(e1), mesh.vertices[v].dot(e2)); };
  for (int t : tris)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
      if (uses[edge_key(a, b)] != 1) continue;
      o.from.push_back(project(a));
      o.to.push_back(project(b));
      o.lo = o.lo.cwiseMin(o.from.back()).cwiseMin(o.to.back());
      o.hi = o.hi.cwiseMax(o.from.back()).cwiseMax(o.to.back());
    }
  return o;
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double segment_distance(const Eigen::Vector2d& a0, const Eigen::Vector2d& a1, const Eigen::Vector2d& b0,
                        const Eigen::Vector2d& b1) {
  const double d1 = cross2(a1 - a0, b0 - a0), d2 = cross2(a1 - a0, b1 - a0);
  const double d3 = cross2(b1 - b0, a0 - b0), d4 = cross2(b1 - b0, a1 - b0);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min({point_segment_distance(a0, b0, b1), point_segment_distance(a1, b0, b1), point_segment_distance(b0, a0, a1),
                   point_segment_distance(b1, a0, a1)});
}

// Smallest distance between two outlines in their plane; `limit` or more as soon as their bounds
// are further apart than `limit`.
double outline_gap(const Outline& a, const Outline& b, double limit) {
  if (a.from.empty() || b.from.empty()) return std::numeric_limits<double>::infinity();
  const Eigen::Vector2d sep = (a.lo - b.hi).cwiseMax(b.lo - a.hi).cwiseMax(0.0);
  if (sep.norm() > limit) return sep.norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.from.size(); ++i) {
    // Segments of b further than the best so far along either axis cannot do better.
    const Eigen::Vector2d alo = a.from[i].cwiseMin(a.to[i]), ahi = a.from[i].cwiseMax(a.to[i]);
    if (((alo - b.hi).cwiseMax(b.lo - ahi).cwiseMax(0.0)).norm() > std::min(best, limit)) continue;
    for (std::size_t j = 0; j < b.from.size(); ++j) {
      best = std::min(best, segment_distance(a.from[i], a.to[i], b.from[j], b.to[j]));
      if (best <= 0.0) return 0.0;
    }
  }
  return best;
}

}  // namespace

void fit_covering_rectangle(PlanarFeature& plane, const std::vector<Eigen::Vector3d>& points_O) {
  const Eigen::Vector3d n = plane.normal_O.normalized();
  const Eigen::Vector3d e1 = any_orthogonal(n), e2 = n.cross(e1);
  const Eigen::Vector3d origin = plane.offset * n;
  std::vector<Eigen::Vector2d> q;
  q.reserve(points_O.size());
  for (const auto& p : points_O) q.emplace_back((p - origin).dot(e1), (p - origin).dot(e2));
  const auto hull = convex_hull_2d(q);
  if (hull.empty()) return;
  double best_area = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_u(1, 0), best_c = hull[0];
  double best_hu = 0, best_hv = 0;
  // The min-area rectangle has a side on a hull edge (Freeman & Shapira 1975).
  const std::size_t m = hull.size();
  for (std::size_t i = 0; i < std::max<std::size_t>(m, 1); ++i) {
    Eigen::Vector2d u = m >= 2 ? Eigen::Vector2d(hull[(i + 1) % m] - hull[i]) : Eigen::Vector2d(1, 0);
    if (u.norm() <= 0) continue;
    u.normalize();
    const Eigen::Vector2d v(-u.y(), u.x());
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : hull) {
      umin = std::min(umin, p.dot(u));
      umax = std::max(umax, p.dot(u));
      vmin = std::min(vmin, p.dot(v));
      vmax = std::max(vmax, p.dot(v));
    }
    const double area = (umax - umin) * (vmax - vmin);
    if (area < best_area * (1.0 - 1e-12)) {
      best_area = area;
      best_u = u;
      best_hu = 0.5 * (umax - umin);
      best_hv = 0.5 * (vmax - vmin);
      best_c = 0.5 * (umin + umax) * u + 0.5 * (vmin + vmax) * v;
    }
  }
  // Longer side along u, so the rectangle is described the same way whatever the hull order.
  Eigen::Vector2d u2 = best_u, v2(-best_u.y(), best_u.x());
  if (best_hv > best_hu) {
    std::swap(best_hu, best_hv);
    u2 = v2;
  }
  Eigen::Vector3d u = (u2.x() * e1 + u2.y() * e2).normalized();
  u = canonical_axis(u);
  plane.rect_axis_u_O = u;
  plane.rect_axis_v_O = n.cross(u);
  plane.rect_center_O = origin + best_c.x() * e1 + best_c.y() * e2;
  plane.rect_half_u = best_hu;
  plane.rect_half_v = best_hv;
}

MeshFeatures extract_features(const TriangleMesh& mesh, const ModelExtractParams& params) {
  MeshFeatures out;
  const std::size_t nt = mesh.triangles.size();
  std::vector<Eigen::Vector3d> normal(nt);
  std::vector<double> area(nt);
  std::vector<char> usable(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    usable[t] = !is_degenerate(mesh, t);
    normal[t] = mesh.face_normal(t);
    area[t] = mesh.face_area(t);
  }
  // Edge adjacency. Non-manifold edges (3+ triangles) still connect all their triangles.
  std::unordered_map<std::uint64_t, std::vector<int>> edges;
  edges.reserve(nt * 2);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!usable[t]) continue;
    const auto& f = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) edges[edge_key(f[k], f[(k + 1) % 3])].push_back(static_cast<int>(t));
  }
  auto for_each_neighbour = [&](int t, auto&& fn) {
    const auto& f = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const auto it = edges.find(edge_key(f[k], f[(k + 1) % 3]));
      for (int s : it->second)
        if (s != t) fn(s);
    }
  };

  // 1. Planar regions: grow from the largest unassigned triangle across edges to triangles
  //    parallel to the seed whose vertices lie on the seed plane.
  std::vector<int> order;
  for (std::size_t t = 0; t < nt; ++t)
    if (usable[t]) order.push_back(static_cast<int>(t));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
  std::vector<int> region_of(nt, -1);
  std::vector<Region> regions;
  const double cos_tol = std::cos(params.angle_tol);
  std::vector<int> stack;
  for (int seed : order) {
    if (region_of[seed] >= 0) continue;
    const int r = static_cast<int>(regions.size());
    regions.emplace_back();
    Region& R = regions.back();
    const Eigen::Vector3d n0 = normal[seed];
    const double d0 = n0.dot(mesh.vertices[mesh.triangles[seed][0]]);
    region_of[seed] = r;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      R.tris.push_back(t);
      for_each_neighbour(t, [&](int s) {
        if (region_of[s] >= 0 || normal[s].dot(n0) < cos_tol) return;
        const auto& f = mesh.triangles[s];
        for (int k = 0; k < 3; ++k)
          if (std::abs(n0.dot(mesh.vertices[f[k]]) - d0) > params.distance_tol) return;
        region_of[s] = r;
        stack.push_back(s);
      });
    }
    std::sort(R.tris.begin(), R.tris.end());
    Eigen::Vector3d nsum = Eigen::Vector3d::Zero(), csum = Eigen::Vector3d::Zero();
    for (int t : R.tris) {
      const auto& f = mesh.triangles[t];
      nsum += area[t] * normal[t];
      csum += area[t] * (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
      R.area += area[t];
    }
    R.normal = nsum.norm() > 0 ? Eigen::Vector3d(nsum.normalized()) : n0;
    R.centroid = R.area > 0 ? Eigen::Vector3d(csum / R.area) : mesh.vertices[mesh.triangles[seed][0]];
  }
  const int nr = static_cast<int>(regions.size());

  // Region adjacency (sorted, unique) for the cylinder search.
  std::vector<std::vector<int>> adj(nr);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!usable[t]) continue;
    const int r = region_of[t];
    for_each_neighbour(static_cast<int>(t), [&](int s) {
      if (region_of[s] != r) adj[r].push_back(region_of[s]);
    });
  }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }

  // 2. Cylinders: from a smooth crease between two regions, the axis is the cross product of
  //    their normals; grow across smooth creases to regions whose normal is ⊥ that axis, then
  //    require the vertices to lie on one circle (pruning regions that do not).
  std::vector<int> cyl_of(nr, -1);
  std::vector<char> tried(nr, 0);
  std::vector<int> in(nr, 0);  // visit stamps: no O(regions) clear per attempt
  int stamp = 0;
  const double cos_smooth = std::cos(params.smooth_angle);
  const double sin_axis = std::sin(params.cylinder_axis_tol);
  const double mesh_size = mesh.bounding_box().size().norm();
  struct CylinderFound {
    CylindricalFeature feature;
    std::vector<int> regions;
  };
  std::vector<CylinderFound> found;
  auto region_vertices = [&](const std::vector<int>& rs) {
    std::vector<int> vs;
    for (int r : rs)
      for (int t : regions[r].tris)
        for (int k = 0; k < 3; ++k) vs.push_back(mesh.triangles[t][k]);
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    return vs;
  };
  for (int r = 0; r < nr; ++r) {
    if (cyl_of[r] >= 0 || tried[r]) continue;
    int attempts = 0;
    for (int s : adj[r]) {
      if (cyl_of[r] >= 0 || attempts >= 2) break;
      if (cyl_of[s] >= 0) continue;
      const double c = regions[r].normal.dot(regions[s].normal);
      if (c < cos_smooth || c > cos_tol) continue;
      ++attempts;
      Eigen::Vector3d axis = regions[r].normal.cross(regions[s].normal).normalized();
      // Grow facet by facet, each new region's vertices on the circle fitted so far (refitted as
      // the group doubles): a flat face tangent to the cylinder stops the growth.
      std::vector<int> group{r, s};
      ++stamp;
      in[r] = in[s] = stamp;
      Eigen::Vector3d e1 = any_orthogonal(axis), e2 = axis.cross(e1);
      Eigen::Vector2d c2;
      double radius = 0;
      auto refit = [&]() {
        if (group.size() > 2) {
          Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
          for (int g : group) S += regions[g].area * regions[g].normal * regions[g].normal.transpose();
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
          axis = es.eigenvectors().col(0).normalized();
          e1 = any_orthogonal(axis);
          e2 = axis.cross(e1);
        }
        std::vector<Eigen::Vector2d> q;
        for (int v : region_vertices(group)) q.emplace_back(mesh.vertices[v].dot(e1), mesh.vertices[v].dot(e2));
        return fit_circle(q, c2, radius);
      };
      auto on_circle = [&](int g) {
        const double tol = params.cylinder_fit_tol * radius + params.distance_tol;
        for (int t : regions[g].tris)
          for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3d& p = mesh.vertices[mesh.triangles[t][k]];
            if (std::abs((Eigen::Vector2d(p.dot(e1), p.dot(e2)) - c2).norm() - radius) > tol) return false;
          }
        return true;
      };
      if (!refit() || radius > mesh_size) continue;
      std::size_t fitted = group.size();
      for (std::size_t i = 0; i < group.size(); ++i) {
        const int g = group[i];
        for (int q : adj[g]) {
          if (in[q] == stamp || cyl_of[q] >= 0) continue;
          const double cq = regions[g].normal.dot(regions[q].normal);
          if (cq < cos_smooth || std::abs(regions[q].normal.dot(axis)) > sin_axis || !on_circle(q)) continue;
          in[q] = stamp;
          group.push_back(q);
          if (group.size() >= 2 * fitted) {
            if (!refit()) break;
            fitted = group.size();
          }
        }
      }
      for (int iter = 0; iter < 4 && static_cast<int>(group.size()) >= params.min_cylinder_facets; ++iter) {
        // Axis: the direction least represented among the facet normals.
        Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
        for (int g : group) S += regions[g].area * regions[g].normal * regions[g].normal.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
        axis = es.eigenvectors().col(0).normalized();
        e1 = any_orthogonal(axis);
        e2 = axis.cross(e1);
        const auto vs = region_vertices(group);
        std::vector<Eigen::Vector2d> q;
        for (int v : vs) q.emplace_back(mesh.vertices[v].dot(e1), mesh.vertices[v].dot(e2));
        if (!fit_circle(q, c2, radius)) break;
        const double tol = params.cylinder_fit_tol * radius + params.distance_tol;
        std::vector<int> keep;
        for (int g : group) {
          double worst = 0;
          for (int t : regions[g].tris)
            for (int k = 0; k < 3; ++k) {
              const Eigen::Vector3d& p = mesh.vertices[mesh.triangles[t][k]];
              worst = std::max(worst, std::abs((Eigen::Vector2d(p.dot(e1), p.dot(e2)) - c2).norm() - radius));
            }
          // A cylinder's facet normals are all ⊥ its axis; a patch of a sphere or a dome that fits a
          // large circle has normals leaning along the axis as well.
          if (worst <= tol && std::abs(regions[g].normal.dot(axis)) <= sin_axis) keep.push_back(g);
        }
        if (keep.size() != group.size()) {
          group = keep;
          continue;
        }
        if (static_cast<int>(group.size()) < params.min_cylinder_facets) break;
        double a = 0, convex_area = 0, tmin = 1e300, tmax = -1e300;
        const Eigen::Vector3d center_line = c2.x() * e1 + c2.y() * e2;
        for (int g : group) {
          a += regions[g].area;
          const Eigen::Vector3d radial = regions[g].centroid - center_line - axis * axis.dot(regions[g].centroid);
          if (radial.dot(regions[g].normal) > 0) convex_area += regions[g].area;
        }
        for (int v : vs) {
          tmin = std::min(tmin, axis.dot(mesh.vertices[v]));
          tmax = std::max(tmax, axis.dot(mesh.vertices[v]));
        }
        // Facets of a tessellated cylinder span a noticeable angle; a fold of nearly flat
        // regions that happens to fit a huge circle is not a cylinder.
        std::vector<double> ang;
        for (int g : group) ang.push_back(std::atan2(regions[g].normal.dot(e2), regions[g].normal.dot(e1)));
        if (a < params.min_cylinder_area || radius > mesh_size || angular_span(std::move(ang)) < params.min_cylinder_span) break;
        CylinderFound cf;
        cf.feature.axis_O = canonical_axis(axis);
        cf.feature.radius = radius;
        cf.feature.half_length = 0.5 * (tmax - tmin);
        cf.feature.center_O = center_line + axis * (0.5 * (tmin + tmax));
        cf.feature.area = a;
        cf.feature.convex = convex_area >= 0.5 * a;
        cf.regions = group;
        for (int g : group) cyl_of[g] = static_cast<int>(found.size());
        found.push_back(std::move(cf));
        break;
      }
    }
    tried[r] = 1;
  }

  // Pieces of one cylinder split by a seam or a groove: same axis line, radius and sense.
  for (std::size_t i = 0; i < found.size(); ++i)
    for (std::size_t j = found.size(); j-- > i + 1;) {
      CylindricalFeature& A = found[i].feature;
      const CylindricalFeature& B = found[j].feature;
      const Eigen::Vector3d d = B.center_O - A.center_O;
      const double tol = params.cylinder_fit_tol * A.radius + params.distance_tol;
      if (std::abs(A.axis_O.dot(B.axis_O)) < std::cos(params.cylinder_axis_tol) || A.convex != B.convex ||
          std::abs(A.radius - B.radius) > tol || (d - A.axis_O * A.axis_O.dot(d)).norm() > tol)
        continue;
      const double ta = 0.0, tb = A.axis_O.dot(d);
      const double lo = std::min(ta - A.half_length, tb - B.half_length), hi = std::max(ta + A.half_length, tb + B.half_length);
      A.radius = (A.area * A.radius + B.area * B.radius) / (A.area + B.area);
      A.area += B.area;
      A.center_O = A.center_O + A.axis_O * (0.5 * (lo + hi));
      A.half_length = 0.5 * (hi - lo);
      found[i].regions.insert(found[i].regions.end(), found[j].regions.begin(), found[j].regions.end());
      found.erase(found.begin() + static_cast<std::ptrdiff_t>(j));
    }

  // Fillets are not features: below the radius recognition's cylinder fit accepts, or narrower
  // (arc) or shorter (along the axis) than the normals of a few pixels need to turn across, a
  // range finder sees no cylinder there, and no plane in their facets either.
  constexpr int kFillet = -2;
  for (std::size_t i = found.size(); i-- > 0;) {
    const CylindricalFeature& c = found[i].feature;
    const Eigen::Vector3d e1 = any_orthogonal(c.axis_O), e2 = c.axis_O.cross(e1);
    std::vector<double> ang;
    for (int g : found[i].regions) ang.push_back(std::atan2(regions[g].normal.dot(e2), regions[g].normal.dot(e1)));
    const double span = angular_span(std::move(ang));
    if (c.radius >= params.min_cylinder_radius && c.radius * std::min(span, M_PI) >= params.min_cylinder_width &&
        2 * c.half_length >= params.min_cylinder_width)
      continue;
    ++out.fillets;
    out.fillet_area += c.area;
    for (int g : found[i].regions) cyl_of[g] = kFillet;
    found.erase(found.begin() + static_cast<std::ptrdiff_t>(i));
  }

  // 3. Coplanar faces split by a groove, a slot, a chamfer or a seam become one face: the range
  //    finder's region growing bridges a gap of a few pixels, so the scene shows one patch where
  //    the mesh has several faces, and a patch larger than its model face fails pair matching's
  //    size check. Seeds in order of area; a face takes the regions on the seed's plane that come
  //    within coplanar_gap of one of its regions (so a face cut by two grooves joins up).
  std::vector<int> free_regions;
  for (int r = 0; r < nr; ++r)
    if (cyl_of[r] == -1) free_regions.push_back(r);
  std::stable_sort(free_regions.begin(), free_regions.end(), [&](int a, int b) { return regions[a].area > regions[b].area; });
  std::vector<int> face_of(nr, -1);
  std::vector<std::vector<int>> faces;
  const double cos_coplanar = std::cos(params.coplanar_angle);
  const NormalGrid normal_grid(
      free_regions, [&](int r) -> const Eigen::Vector3d& { return regions[r].normal; }, params.coplanar_angle);
  std::vector<std::vector<int>> verts_of(nr);
  auto vertices_of = [&](int r) -> const std::vector<int>& {
    if (verts_of[r].empty()) verts_of[r] = region_vertices({r});
    return verts_of[r];
  };
  for (int seed : free_regions) {
    if (face_of[seed] >= 0) continue;
    face_of[seed] = static_cast<int>(faces.size());
    faces.push_back({seed});
    std::vector<int>& members = faces.back();
    const Eigen::Vector3d n0 = regions[seed].normal;
    const double d0 = n0.dot(regions[seed].centroid);
    std::vector<int> candidates;
    for (int r : normal_grid.near(n0)) {
      if (face_of[r] >= 0 || regions[r].normal.dot(n0) < cos_coplanar) continue;
      bool on_plane = true;
      for (int v : vertices_of(r))
        if (std::abs(n0.dot(mesh.vertices[v]) - d0) > params.coplanar_offset) {
          on_plane = false;
          break;
        }
      if (on_plane) candidates.push_back(r);
    }
    if (candidates.empty()) continue;
    const Eigen::Vector3d e1 = any_orthogonal(n0), e2 = n0.cross(e1);
    std::unordered_map<int, Outline> outlines;
    auto outline = [&](int r) -> const Outline& {
      auto it = outlines.find(r);
      if (it == outlines.end()) it = outlines.emplace(r, region_outline(mesh, regions[r].tris, e1, e2)).first;
      return it->second;
    };
    for (std::size_t i = 0; i < members.size(); ++i) {
      const Outline& a = outline(members[i]);
      for (int c : candidates) {
        if (face_of[c] >= 0 || outline_gap(a, outline(c), params.coplanar_gap) > params.coplanar_gap) continue;
        face_of[c] = face_of[seed];
        members.push_back(c);
      }
    }
  }

  // 4. Features, largest first (stable: ties keep the seeds' order, itself deterministic).
  struct Face {
    std::vector<int> regions;
    double area = 0.0;
  };
  std::vector<Face> kept;
  for (const auto& members : faces) {
    Face f{members, 0.0};
    for (int r : members) f.area += regions[r].area;
    if (f.area < params.min_plane_area) {
      ++out.small_faces;
      out.small_face_area += f.area;
      continue;
    }
    kept.push_back(std::move(f));
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Face& a, const Face& b) { return a.area > b.area; });
  for (const Face& f : kept) {
    PlanarFeature p;
    std::vector<int> tris;
    if (f.regions.size() == 1) {
      const Region& R = regions[f.regions[0]];
      p.normal_O = R.normal;
      p.centroid_O = R.centroid;
      tris = R.tris;
    } else {
      Eigen::Vector3d nsum = Eigen::Vector3d::Zero(), csum = Eigen::Vector3d::Zero();
      for (int r : f.regions) {
        nsum += regions[r].area * regions[r].normal;
        csum += regions[r].area * regions[r].centroid;
        tris.insert(tris.end(), regions[r].tris.begin(), regions[r].tris.end());
      }
      std::sort(tris.begin(), tris.end());
      p.normal_O = nsum.normalized();
      p.centroid_O = csum / f.area;
    }
    p.offset = p.normal_O.dot(p.centroid_O);
    p.area = f.area;
    std::vector<Eigen::Vector3d> pts;
    for (int v : region_vertices(f.regions)) pts.push_back(mesh.vertices[v]);
    fit_covering_rectangle(p, pts);
    // Slivers (a fillet or a facet of a curved surface) are too narrow for a range sensor to fit.
    if (2 * p.rect_half_v < params.min_plane_width) {
      ++out.small_faces;
      out.small_face_area += f.area;
      continue;
    }
    out.merged_faces += static_cast<int>(f.regions.size()) - 1;
    out.planes.push_back(p);
    out.plane_triangles.push_back(std::move(tris));
  }
  std::vector<int> cyl_order(found.size());
  std::iota(cyl_order.begin(), cyl_order.end(), 0);
  std::stable_sort(cyl_order.begin(), cyl_order.end(),
                   [&](int a, int b) { return found[a].feature.area > found[b].feature.area; });
  for (int c : cyl_order) {
    out.cylinders.push_back(found[c].feature);
    std::vector<int> tris;
    for (int g : found[c].regions) tris.insert(tris.end(), regions[g].tris.begin(), regions[g].tris.end());
    std::sort(tris.begin(), tris.end());
    out.cylinder_triangles.push_back(std::move(tris));
  }
  return out;
}

std::vector<FeaturePair> make_pair_table(const std::vector<PlanarFeature>& planes,
                                         const std::vector<CylindricalFeature>& cylinders) {
  std::vector<FeatureRef> refs;
  std::vector<Eigen::Vector3d> dirs;
  for (std::size_t i = 0; i < planes.size(); ++i)
    if (!planes[i].ignore) {
      refs.push_back({FeatureType::kPlane, static_cast<int>(i)});
      dirs.push_back(planes[i].normal_O.normalized());
    }
  for (std::size_t i = 0; i < cylinders.size(); ++i)
    if (!cylinders[i].ignore) {
      refs.push_back({FeatureType::kCylinder, static_cast<int>(i)});
      dirs.push_back(cylinders[i].axis_O.normalized());
    }
  std::vector<FeaturePair> pairs;
  pairs.reserve(refs.size() * (refs.size() > 0 ? refs.size() - 1 : 0));
  for (std::size_t i = 0; i < refs.size(); ++i)
    for (std::size_t j = 0; j < refs.size(); ++j) {
      if (i == j) continue;
      pairs.push_back({refs[i], refs[j], std::acos(std::clamp(dirs[i].dot(dirs[j]), -1.0, 1.0))});
    }
  return pairs;
}

}  // namespace binpick
