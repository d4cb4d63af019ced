// Symmetry detection: candidate rotations from equal planar faces and principal axes, each
// verified by the distance of mapped surface samples to the surface (a uniform grid of triangles).
#include "binpick/core/model_extract.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace binpick {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5).
double point_triangle_distance2(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  const double denom = 1.0 / (va + vb + vc);
  return (ap - ab * (vb * denom) - ac * (vc * denom)).squaredNorm();
}

// "Is p within tol of the surface?" in one cell lookup: each triangle is filed in every cell
// its bounding box, grown by tol, overlaps.
class SurfaceGrid {
 public:
  SurfaceGrid(const TriangleMesh& mesh, double tol) : mesh_(mesh), tol_(tol) {
    const Aabb box = mesh.bounding_box();
    lo_ = box.min - Eigen::Vector3d::Constant(2 * tol);
    const Eigen::Vector3d size = box.size() + Eigen::Vector3d::Constant(4 * tol);
    cell_ = std::max(size.maxCoeff() / 40.0, 2 * tol);
    for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(size[k] / cell_)));
    cells_.resize(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2]);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      Aabb tb;
      for (int k = 0; k < 3; ++k) tb.extend(mesh.vertices[mesh.triangles[t][k]]);
      const auto i0 = index3(tb.min - Eigen::Vector3d::Constant(tol));
      const auto i1 = index3(tb.max + Eigen::Vector3d::Constant(tol));
      for (int x = i0[0]; x <= i1[0]; ++x)
        for (int y = i0[1]; y <= i1[1]; ++y)
          for (int z = i0[2]; z <= i1[2]; ++z) cells_[flat(x, y, z)].push_back(static_cast<int>(t));
    }
  }
  bool near(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = (p - lo_) / cell_;
    for (int k = 0; k < 3; ++k)
      if (q[k] < 0 || q[k] >= dims_[k]) return false;
    const auto i = index3(p);
    const double tol2 = tol_ * tol_;
    for (int t : cells_[flat(i[0], i[1], i[2])]) {
      const auto& f = mesh_.triangles[t];
      if (point_triangle_distance2(p, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]) <= tol2) return true;
    }
    return false;
  }

 private:
  std::array<int, 3> index3(const Eigen::Vector3d& p) const {
    std::array<int, 3> i{};
    for (int k = 0; k < 3; ++k) i[k] = std::clamp(static_cast<int>(std::floor((p[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
    return i;
  }
  std::size_t flat(int x, int y, int z) const { return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x; }
  const TriangleMesh& mesh_;
  double tol_;
  Eigen::Vector3d lo_;
  double cell_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<std::vector<int>> cells_;
};

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return q.toRotationMatrix();
}

// Rotation taking the frame (a, b) to (a2, b2); a/b need not be orthogonal but must not be parallel.
Eigen::Matrix3d frame_of(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Matrix3d F;
  F.col(0) = a.normalized();
  F.col(1) = (b - F.col(0) * F.col(0).dot(b)).normalized();
  F.col(2) = F.col(0).cross(F.col(1));
  return F;
}

bool contains_rotation(const std::vector<Eigen::Matrix3d>& set, const Eigen::Matrix3d& R, double tol = 1e-3) {
  return std::any_of(set.begin(), set.end(), [&](const Eigen::Matrix3d& S) { return rotation_angle_between(S, R) < tol; });
}

}  // namespace

SymmetryGroup detect_symmetries(const TriangleMesh& mesh, const std::vector<PlanarFeature>& planes,
                                const std::vector<CylindricalFeature>& cylinders, const ModelExtractParams& params,
                                double diameter) {
  SymmetryGroup group;
  group.rotations.push_back(Eigen::Matrix3d::Identity());
  if (mesh.triangles.empty()) return group;
  // Area centroid and second moment of the surface: independent of how it is tessellated, and
  // defined for open meshes too. ∫ x xᵀ over a triangle = A/12 (Σ vᵢvᵢᵀ + (Σvᵢ)(Σvᵢ)ᵀ).
  double total_area = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    const double a = mesh.face_area(t);
    total_area += a;
    c += a * (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
  }
  if (!(total_area > 0)) return group;
  c /= total_area;
  group.center_O = c;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d v0 = mesh.vertices[f[0]] - c, v1 = mesh.vertices[f[1]] - c, v2 = mesh.vertices[f[2]] - c;
    const Eigen::Vector3d s = v0 + v1 + v2;
    M += mesh.face_area(t) / 12.0 * (v0 * v0.transpose() + v1 * v1.transpose() + v2 * v2.transpose() + s * s.transpose());
  }
  if (!(diameter > 0)) diameter = mesh.diameter();
  const double tol = params.symmetry_tol * diameter;
  const SurfaceGrid grid(mesh, tol);
  const SurfaceGrid outer(mesh, std::max(tol, params.symmetry_max_deviation * diameter));

  // Samples spread evenly over the surface's area (so a fraction of samples is a fraction of the
  // surface, however finely a detail is tessellated): the k-th falls where the cumulative area
  // passes (k + ½)·A/N, at a low-discrepancy point of that triangle. Deterministic.
  constexpr std::size_t kSamples = 3000;
  std::vector<Eigen::Vector3d> samples;
  samples.reserve(kSamples);
  {
    double cumulative = 0;
    std::size_t t = 0;
    for (std::size_t k = 0; k < kSamples; ++k) {
      const double target = (static_cast<double>(k) + 0.5) * total_area / static_cast<double>(kSamples);
      while (t + 1 < mesh.triangles.size() && cumulative + mesh.face_area(t) < target) cumulative += mesh.face_area(t++);
      double u = std::fmod(0.5 + 0.7548776662466927 * static_cast<double>(k), 1.0);
      double v = std::fmod(0.5 + 0.5698402909980532 * static_cast<double>(k), 1.0);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      const auto& f = mesh.triangles[t];
      const Eigen::Vector3d& a = mesh.vertices[f[0]];
      samples.push_back(a + u * (mesh.vertices[f[1]] - a) + v * (mesh.vertices[f[2]] - a) - c);
    }
  }
  // A few samples may miss (small asymmetric details such as a key, a label or a sprue stub, as
  // BOP treats symmetry "up to small details"); the rest must land on the surface, and none may
  // move farther than symmetry_max_deviation (a detail, not a different part of the shape).
  const std::size_t allowed_misses =
      static_cast<std::size_t>(std::floor((1.0 - params.symmetry_inlier_fraction) * static_cast<double>(samples.size())));
  auto verify = [&](const Eigen::Matrix3d& R) {
    std::size_t misses = 0;
    for (const auto& s : samples) {
      const Eigen::Vector3d p = R * s + c;
      if (!grid.near(p) && (++misses > allowed_misses || !outer.near(p))) return false;
    }
    return true;
  };

  std::vector<Eigen::Matrix3d> candidates;
  auto add_candidate = [&](const Eigen::Matrix3d& R) {
    const Eigen::Matrix3d Q = orthonormalize(R);
    if (!contains_rotation(candidates, Q)) candidates.push_back(Q);
  };

  // (a) Pairs of equal planar faces: the two largest non-parallel faces (p, q) must go to faces
  //     (p2, q2) of the same areas, the same distances from the centroid and the same angle.
  if (planes.size() >= 2) {
    const int p = 0;
    int q = -1;
    for (std::size_t i = 1; i < planes.size(); ++i)
      if (std::abs(planes[i].normal_O.dot(planes[p].normal_O)) < 0.95) {
        q = static_cast<int>(i);
        break;
      }
    if (q >= 0) {
      auto same = [&](const PlanarFeature& x, const PlanarFeature& y) {
        return std::abs(x.area - y.area) <= 0.05 * std::max(x.area, y.area) &&
               std::abs((x.offset - x.normal_O.dot(c)) - (y.offset - y.normal_O.dot(c))) <= tol;
      };
      const double angle = planes[p].normal_O.dot(planes[q].normal_O);
      const Eigen::Matrix3d F = frame_of(planes[p].normal_O, planes[q].normal_O);
      for (const auto& p2 : planes) {
        if (!same(planes[p], p2)) continue;
        for (const auto& q2 : planes) {
          if (&q2 == &p2 || !same(planes[q], q2)) continue;
          if (std::abs(p2.normal_O.dot(q2.normal_O) - angle) > 0.03) continue;
          add_candidate(frame_of(p2.normal_O, q2.normal_O) * F.transpose());
        }
      }
    }
  }

  // (b) Principal axes: 180° flips; around an axis of equal inertia, n-fold and continuous
  //     rotations and flips about perpendicular axes.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  const Eigen::Vector3d lam = es.eigenvalues();
  const Eigen::Matrix3d E = es.eigenvectors();
  const double eq_tol = 0.02 * std::max(lam.maxCoeff(), 1e-300);
  const bool e01 = std::abs(lam[0] - lam[1]) < eq_tol, e12 = std::abs(lam[1] - lam[2]) < eq_tol;
  // Principal axes of a nearly symmetric CAD mesh are a little off; snap them to the nearest
  // cylinder axis or face normal, which are exact.
  auto snap = [&](const Eigen::Vector3d& a) -> Eigen::Vector3d {
    for (const auto& cy : cylinders)
      if (std::abs(cy.axis_O.dot(a)) > std::cos(0.1)) return cy.axis_O;
    for (const auto& pl : planes)
      if (std::abs(pl.normal_O.dot(a)) > std::cos(0.1)) return pl.normal_O;
    return a;
  };
  for (int k = 0; k < 3; ++k) add_candidate(Eigen::AngleAxisd(kPi, snap(E.col(k))).toRotationMatrix());
  if (e01 != e12) {
    const Eigen::Vector3d axis = snap(e01 ? E.col(2) : E.col(0));
    const bool continuous = verify(Eigen::AngleAxisd(0.61, axis).toRotationMatrix()) &&
                            verify(Eigen::AngleAxisd(1.93, axis).toRotationMatrix()) &&
                            verify(Eigen::AngleAxisd(2.87, axis).toRotationMatrix());
    std::vector<Eigen::Vector3d> perpendicular{e01 ? E.col(0) : E.col(1), e01 ? E.col(1) : E.col(2)};
    for (const auto& pl : planes)
      if (std::abs(pl.normal_O.dot(axis)) < 0.02) perpendicular.push_back(pl.normal_O);
    // Directions to the samples farthest from the axis: flip axes of n-gonal parts pass through
    // a vertex or an edge midpoint.
    std::vector<std::pair<double, Eigen::Vector3d>> radial;
    const std::size_t vstride = std::max<std::size_t>(1, mesh.vertices.size() / 1500);
    for (std::size_t i = 0; i < mesh.vertices.size(); i += vstride) {
      const Eigen::Vector3d s = mesh.vertices[i] - c;
      const Eigen::Vector3d r = s - axis * axis.dot(s);
      radial.emplace_back(r.norm(), r);
    }
    std::stable_sort(radial.begin(), radial.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t i = 0; i < std::min<std::size_t>(radial.size(), 16); ++i)
      if (radial[i].first > 1e-9) perpendicular.push_back(radial[i].second.normalized());
    if (continuous) {
      group.continuous_axis_O = axis;
      for (const auto& d : perpendicular) {
        const Eigen::Matrix3d F = Eigen::AngleAxisd(kPi, d).toRotationMatrix();
        if (verify(F)) {
          group.rotations.push_back(orthonormalize(F));
          break;
        }
      }
      return group;
    }
    // The largest n whose every power k·2π/n maps the shape onto itself: a partial overlap of a
    // small detail with its own slightly rotated copy can pass one small angle, not all powers.
    for (int n = params.max_symmetry_fold; n >= 2; --n) {
      bool all = true;
      for (int k = 1; k < n && all; ++k) all = verify(Eigen::AngleAxisd(2 * kPi * k / n, axis).toRotationMatrix());
      if (!all) continue;
      for (int k = 1; k < n; ++k)
        group.rotations.push_back(orthonormalize(Eigen::AngleAxisd(2 * kPi * k / n, axis).toRotationMatrix()));
      break;
    }
    for (const auto& d : perpendicular) add_candidate(Eigen::AngleAxisd(kPi, d).toRotationMatrix());
  }

  // Within the tolerances a slight turn maps any shape nearly onto itself: a symmetry turns by at
  // least the smallest n-fold step tested, and two rotations closer than that are one symmetry.
  const double min_turn = 2 * kPi / params.max_symmetry_fold - 1e-6;
  auto turns = [&](const Eigen::Matrix3d& R) { return rotation_angle_between(R, Eigen::Matrix3d::Identity()) >= min_turn; };
  for (const auto& R : candidates)
    if (turns(R) && !contains_rotation(group.rotations, R, min_turn) && verify(R)) group.rotations.push_back(R);
  // Closure: products of symmetries are symmetries (re-verified, so tolerances cannot drift).
  for (std::size_t i = 0; i < group.rotations.size() && group.rotations.size() < 256; ++i)
    for (std::size_t j = 1; j < group.rotations.size() && group.rotations.size() < 256; ++j) {
      const Eigen::Matrix3d P = orthonormalize(group.rotations[i] * group.rotations[j]);
      if (turns(P) && !contains_rotation(group.rotations, P, min_turn) && verify(P)) group.rotations.push_back(P);
    }
  return group;
}

}  // namespace binpick
