#include "binpick/core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace binpick {

Eigen::Vector3d TriangleMesh::face_normal(std::size_t t) const {
  const auto& f = triangles[t];
  const Eigen::Vector3d c = (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
  const double n = c.norm();
  return n > 0 ? Eigen::Vector3d(c / n) : Eigen::Vector3d::Zero();
}

double TriangleMesh::face_area(std::size_t t) const {
  const auto& f = triangles[t];
  return 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
}

double TriangleMesh::area() const {
  double a = 0;
  for (std::size_t t = 0; t < triangles.size(); ++t) a += face_area(t);
  return a;
}

double TriangleMesh::volume() const {
  double v = 0;
  for (const auto& f : triangles) v += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]])) / 6.0;
  return v;
}

Eigen::Vector3d TriangleMesh::centroid() const {
  double v = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& f : triangles) {
    const double dv = vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]])) / 6.0;
    v += dv;
    c += dv * (vertices[f[0]] + vertices[f[1]] + vertices[f[2]]) / 4.0;
  }
  if (std::abs(v) > 1e-15) return c / v;
  double a = 0;
  c.setZero();
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const double da = face_area(t);
    const auto& f = triangles[t];
    a += da;
    c += da * (vertices[f[0]] + vertices[f[1]] + vertices[f[2]]) / 3.0;
  }
  return a > 0 ? Eigen::Vector3d(c / a) : Eigen::Vector3d::Zero();
}

Aabb TriangleMesh::bounding_box() const {
  Aabb box;
  for (const auto& v : vertices) box.extend(v);
  return box;
}

bool TriangleMesh::is_watertight() const {
  if (triangles.empty()) return false;
  // Directed edge counts: each directed edge once, and its reverse once.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : triangles)
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    const auto reverse = directed.find({edge.second, edge.first});
    if (reverse == directed.end() || reverse->second != 1) return false;
  }
  return true;
}

double TriangleMesh::diameter() const {
  // Exact O(n²) on the distinct vertices; meshes here have at most tens of thousands of vertices,
  // so restrict the quadratic pass to the convex-hull-ish extremes along many directions.
  if (vertices.size() <= 3000) {
    double d2 = 0;
    for (std::size_t i = 0; i < vertices.size(); ++i)
      for (std::size_t j = i + 1; j < vertices.size(); ++j) d2 = std::max(d2, (vertices[i] - vertices[j]).squaredNorm());
    return std::sqrt(d2);
  }
  std::vector<std::size_t> extremes;
  for (int a = 0; a < 64; ++a) {
    const double phi = std::acos(1.0 - 2.0 * (a + 0.5) / 64.0), theta = a * 2.399963229728653;
    const Eigen::Vector3d dir(std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta), std::cos(phi));
    std::size_t best = 0;
    double best_v = -1e300;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const double v = vertices[i].dot(dir);
      if (v > best_v) {
        best_v = v;
        best = i;
      }
    }
    extremes.push_back(best);
  }
  double d2 = 0;
  for (std::size_t i : extremes)
    for (std::size_t j = 0; j < vertices.size(); ++j) d2 = std::max(d2, (vertices[i] - vertices[j]).squaredNorm());
  return std::sqrt(d2);
}

TriangleMesh TriangleMesh::transformed(const Pose& X) const {
  TriangleMesh out = *this;
  for (auto& v : out.vertices) v = X * v;
  return out;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const int base = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& f : other.triangles) triangles.emplace_back(f.array() + base);
}

void TriangleMesh::weld(double tolerance) {
  // Grid hashing: vertices in the same or neighbouring cell within tolerance merge to the first seen.
  const double cell = std::max(tolerance, 1e-12);
  auto key = [cell](const Eigen::Vector3d& p) {
    return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / cell)),
                                    static_cast<long long>(std::floor(p.y() / cell)),
                                    static_cast<long long>(std::floor(p.z() / cell))};
  };
  std::map<std::array<long long, 3>, std::vector<int>> grid;
  std::vector<int> remap(vertices.size());
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const auto k = key(vertices[i]);
    int found = -1;
    for (long long dx = -1; dx <= 1 && found < 0; ++dx)
      for (long long dy = -1; dy <= 1 && found < 0; ++dy)
        for (long long dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((kept[j] - vertices[i]).norm() <= tolerance) {
              found = j;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<int>(kept.size());
      kept.push_back(vertices[i]);
      grid[k].push_back(found);
    }
    remap[i] = found;
  }
  std::vector<Eigen::Vector3i> tris;
  tris.reserve(triangles.size());
  for (const auto& f : triangles) {
    const Eigen::Vector3i g(remap[f[0]], remap[f[1]], remap[f[2]]);
    if (g[0] != g[1] && g[1] != g[2] && g[0] != g[2]) tris.push_back(g);
  }
  vertices = std::move(kept);
  triangles = std::move(tris);
}

TriangleMesh make_box_mesh(const Eigen::Vector3d& h) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
  // Faces as quads (outward, counter-clockwise seen from outside).
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

}  // namespace binpick
