#include "binpick/sim/convex_hull.hpp"

#include "bullet_conversions.hpp"

#include <LinearMath/btConvexHullComputer.h>

namespace binpick::sim {

TriangleMesh convex_hull(const std::vector<Eigen::Vector3d>& points, double shrink) {
  TriangleMesh hull;
  if (points.size() < 4) return hull;
  std::vector<double> coords;
  coords.reserve(3 * points.size());
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer computer;
  // shrinkClamp 0.25: never shrink more than a quarter of the hull's inner radius, so thin parts
  // keep a body.
  const btScalar result = computer.compute(coords.data(), 3 * sizeof(double), static_cast<int>(points.size()),
                                           static_cast<btScalar>(shrink), static_cast<btScalar>(0.25));
  if (result < 0 || computer.faces.size() < 4) return hull;
  // Without shrinking the hull's vertices are input points: keep their double coordinates
  // (Bullet computes in float).
  for (int i = 0; i < computer.vertices.size(); ++i) {
    const int original = computer.original_vertex_index[i];
    hull.vertices.push_back(shrink == 0.0 && original >= 0 ? points[static_cast<std::size_t>(original)]
                                                           : sim_detail::to_eigen(computer.vertices[i]));
  }
  for (int f = 0; f < computer.faces.size(); ++f) {
    // Faces are planar n-gons listed counter-clockwise seen from outside: fan-triangulate.
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const int a = first->getSourceVertex();
    const btConvexHullComputer::Edge* edge = first->getNextEdgeOfFace();
    while (edge->getTargetVertex() != a) {
      hull.triangles.emplace_back(a, edge->getSourceVertex(), edge->getTargetVertex());
      edge = edge->getNextEdgeOfFace();
    }
  }
  // The hull computer may return a flat hull (coplanar input): no volume, no body.
  if (hull.volume() <= 0.0) return TriangleMesh{};
  return hull;
}

TriangleMesh margin_hull(const std::vector<Eigen::Vector3d>& points, double margin) {
  TriangleMesh shrunk = margin > 0.0 ? convex_hull(points, margin) : TriangleMesh{};
  if (shrunk.empty()) return convex_hull(points);
  // Weld within a quarter margin: a split vertex's copies lie about margin * (angle between the
  // split faces) apart, true neighbours at least an edge length.
  const double weld = 0.25 * margin;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  for (const auto& p : shrunk.vertices) {
    std::size_t k = 0;
    while (k < sums.size() && (sums[k] / counts[k] - p).norm() > weld) ++k;
    if (k == sums.size()) {
      sums.push_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[k] += p;
    counts[k] += 1;
  }
  if (sums.size() == shrunk.vertices.size()) return shrunk;
  std::vector<Eigen::Vector3d> welded;
  for (std::size_t k = 0; k < sums.size(); ++k) welded.push_back(sums[k] / counts[k]);
  TriangleMesh out = convex_hull(welded);
  return out.empty() ? shrunk : out;
}

MassProperties mass_properties(const TriangleMesh& mesh) {
  // Signed tetrahedra from a reference point (the first vertex, for numerical range): volume,
  // first and second moments; the covariance formula for a tetrahedron with one vertex at the
  // reference is exact.
  MassProperties out;
  if (mesh.triangles.empty()) return out;
  const Eigen::Vector3d ref = mesh.vertices[static_cast<std::size_t>(mesh.triangles.front().x())];
  double volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ r r^T dV about ref
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t.x())] - ref;
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(t.y())] - ref;
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(t.z())] - ref;
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    first += v * (a + b + c) / 4.0;
    const Eigen::Vector3d s = a + b + c;
    second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(volume > 0.0)) return out;
  out.volume = volume;
  const Eigen::Vector3d com_rel = first / volume;
  out.center_of_mass = ref + com_rel;
  const Eigen::Matrix3d cov = second - volume * com_rel * com_rel.transpose();
  out.inertia_per_density = cov.trace() * Eigen::Matrix3d::Identity() - cov;
  return out;
}

}  // namespace binpick::sim
