// Vote lines, rectangle bounds and position clustering.
#include "positions.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

namespace binpick::recognition {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Rows {
  std::vector<Eigen::Vector3d> a;
  std::vector<double> b;
  void add(const Eigen::Vector3d& row, double rhs) {
    a.push_back(row);
    b.push_back(rhs);
  }
};

// |alpha - s·beta| <= h  intersected into [lo, hi]; false when impossible for every s.
bool clip(double alpha, double beta, double h, double& lo, double& hi) {
  h += 1e-9;  // full faces give a single point: keep it despite rounding
  if (std::abs(beta) < 1e-9) return std::abs(alpha) <= h;
  double a = (alpha - h) / beta, c = (alpha + h) / beta;
  if (a > c) std::swap(a, c);
  lo = std::max(lo, a);
  hi = std::min(hi, c);
  return lo <= hi;
}

// Bounds from one plane correspondence: the patch (corners, or centre only) inside the model face.
bool bound_plane(const ScenePlane& sp, const PlanarFeature& mp, const Eigen::Matrix3d& R, const Eigen::Vector3d& p0,
                 const Eigen::Vector3d& d, double slack, bool corners, double& lo, double& hi) {
  const Eigen::Vector3d U = R * mp.rect_axis_u_O, V = R * mp.rect_axis_v_O, C = R * mp.rect_center_O;
  std::vector<Eigen::Vector3d> pts;
  if (corners && (sp.rect_half_u > 0.0 || sp.rect_half_v > 0.0)) {
    for (int su = -1; su <= 1; su += 2)
      for (int sv = -1; sv <= 1; sv += 2)
        pts.push_back(sp.rect_center_C + su * sp.rect_half_u * sp.rect_axis_u_C + sv * sp.rect_half_v * sp.rect_axis_v_C);
  } else {
    pts.push_back(sp.rect_half_u > 0.0 || sp.rect_half_v > 0.0 ? sp.rect_center_C : sp.centroid_C);
  }
  for (const auto& q : pts) {
    const Eigen::Vector3d w = q - C - p0;
    if (!clip(w.dot(U), d.dot(U), mp.rect_half_u + slack, lo, hi)) return false;
    if (!clip(w.dot(V), d.dot(V), mp.rect_half_v + slack, lo, hi)) return false;
  }
  return true;
}

bool bound_cylinder(const SceneCylinder& sc, const CylindricalFeature& mc, const Eigen::Matrix3d& R, const Eigen::Vector3d& p0,
                    const Eigen::Vector3d& d, double slack, double& lo, double& hi) {
  const Eigen::Vector3d axis = R * mc.axis_O.normalized();
  const double room = std::max(0.0, mc.half_length - sc.half_length) + slack;
  return clip((sc.center_C - R * mc.center_O - p0).dot(axis), d.dot(axis), room, lo, hi);
}

}  // namespace

VoteLine vote_line(const Vote& vote, int vote_index, const Eigen::Matrix3d& R, const ObjectModel& model,
                   const SceneFeatures& scene, double slack) {
  VoteLine line;
  line.vote = vote_index;
  Rows rows;
  Eigen::Vector3d prior = Eigen::Vector3d::Zero();
  for (int k = 0; k < 2; ++k) {
    const SceneRef& s = vote.scene[k];
    const FeatureRef& m = vote.model_feature[k];
    if (s.type == FeatureType::kPlane) {
      const ScenePlane& sp = scene.planes[s.index];
      const PlanarFeature& mp = model.planes[m.index];
      const Eigen::Vector3d n = sp.normal_C.normalized();
      // n·(R p_O + t) = n·c for p_O on the model plane (offset·n_O) and c on the scene plane.
      rows.add(n, n.dot(sp.centroid_C) - mp.offset * n.dot(R * mp.normal_O.normalized()));
      prior += sp.centroid_C - R * mp.centroid_O;
    } else {
      const SceneCylinder& sc = scene.cylinders[s.index];
      const CylindricalFeature& mc = model.cylinders[m.index];
      const Eigen::Vector3d axis = (R * mc.axis_O).normalized();
      const Eigen::Vector3d e1 = any_orthogonal(axis).normalized(), e2 = axis.cross(e1);
      const Eigen::Vector3d w = sc.center_C - R * mc.center_O;
      rows.add(e1, e1.dot(w));
      rows.add(e2, e2.dot(w));
      prior += w;
    }
  }
  prior /= 2.0;
  const int nr = static_cast<int>(rows.a.size());
  line.A.resize(nr, 3);
  line.b.resize(nr);
  for (int r = 0; r < nr; ++r) {
    line.A.row(r) = rows.a[r].transpose();
    line.b[r] = rows.b[r];
  }
  // At most 4 rows (two cylinders): on the stack, without the heap allocations of a dynamic SVD.
  using SmallA = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 4, 3>;
  Eigen::JacobiSVD<SmallA> svd(SmallA(line.A), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  constexpr double kRankTol = 0.05;
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i)
    if (sv[i] > kRankTol) ++rank;
  if (rank < 2) return line;
  Eigen::Vector3d p0 = prior;
  const Eigen::VectorXd resid = line.b - line.A * prior;
  const Eigen::VectorXd ut = svd.matrixU().transpose() * resid;
  for (int i = 0; i < rank; ++i) p0 += svd.matrixV().col(i) * (ut[i] / sv[i]);
  line.point_C = p0;
  line.valid = true;
  if (rank == 3) return line;
  const Eigen::Vector3d d = svd.matrixV().col(2).normalized();
  line.direction_C = d;
  auto bound = [&](bool corners, double& lo, double& hi) {
    lo = -kInf;
    hi = kInf;
    for (int k = 0; k < 2; ++k) {
      const SceneRef& s = vote.scene[k];
      const FeatureRef& m = vote.model_feature[k];
      const bool ok = s.type == FeatureType::kPlane
                          ? bound_plane(scene.planes[s.index], model.planes[m.index], R, p0, d, slack, corners, lo, hi)
                          : bound_cylinder(scene.cylinders[s.index], model.cylinders[m.index], R, p0, d, slack, lo, hi);
      if (!ok) return false;
    }
    return true;
  };
  double lo = 0.0, hi = 0.0;
  if (!bound(true, lo, hi) && !bound(false, lo, hi)) {
    line.valid = false;
    return line;
  }
  double diameter = model.diameter > 0.0 ? model.diameter : 2.0 * model.boundary_box.half_extents.norm();
  line.s_min = std::max(lo, -diameter);
  line.s_max = std::min(hi, diameter);
  return line;
}

double distance_to_line(const VoteLine& line, const Eigen::Vector3d& t, double slack) {
  if (line.is_point()) return (t - line.point_C).norm();
  const double s = std::clamp((t - line.point_C).dot(line.direction_C), line.s_min - slack, line.s_max + slack);
  return (t - line.point_C - s * line.direction_C).norm();
}

Eigen::Vector3d solve_translation(const std::vector<const VoteLine*>& lines, const Eigen::Vector3d& prior) {
  constexpr double kPrior = 1e-4;  // only matters along directions no constraint fixes
  Eigen::Matrix3d AtA = kPrior * Eigen::Matrix3d::Identity();
  Eigen::Vector3d Atb = kPrior * prior;
  for (const VoteLine* l : lines) {
    AtA += l->A.transpose() * l->A;
    Atb += l->A.transpose() * l->b;
  }
  return AtA.ldlt().solve(Atb);
}

std::vector<PositionCluster> cluster_positions(const Peak& peak, const std::vector<Vote>& votes, const ObjectModel& model,
                                               const SceneFeatures& scene, double radius, double slack) {
  std::vector<VoteLine> lines;
  int invalid = 0;
  for (int vi : peak.votes) {
    VoteLine l = vote_line(votes[vi], vi, rotation_for_vote(peak.R_CO, votes[vi], model), model, scene, slack);
    if (l.valid)
      lines.push_back(std::move(l));
    else
      ++invalid;
  }
  struct Candidate {
    Eigen::Vector3d p;
    int kind;  // 2: from two crossing lines or a point, 1: a line's midpoint
  };
  std::vector<Candidate> cands;
  for (const auto& l : lines) cands.push_back({l.point_C + 0.5 * (l.s_min + l.s_max) * l.direction_C, l.is_point() ? 2 : 1});
  for (std::size_t i = 0; i < lines.size(); ++i)
    for (std::size_t j = i + 1; j < lines.size(); ++j) {
      const VoteLine& a = lines[i];
      const VoteLine& b = lines[j];
      if (a.is_point() || b.is_point()) continue;
      const Eigen::Vector3d& d1 = a.direction_C;
      const Eigen::Vector3d& d2 = b.direction_C;
      if (d1.cross(d2).norm() < 0.2) continue;
      // Closest points of the two lines, clamped to their (extended) bounds.
      const Eigen::Vector3d w = a.point_C - b.point_C;
      const double bb = d1.dot(d2), dd = d1.dot(w), ee = d2.dot(w), den = 1.0 - bb * bb;
      double s1 = (bb * ee - dd) / den, s2 = (ee - bb * dd) / den;
      s1 = std::clamp(s1, a.s_min - slack, a.s_max + slack);
      s2 = std::clamp(s2, b.s_min - slack, b.s_max + slack);
      const Eigen::Vector3d p1 = a.point_C + s1 * d1, p2 = b.point_C + s2 * d2;
      if ((p1 - p2).norm() <= radius) cands.push_back({0.5 * (p1 + p2), 2});
    }

  std::vector<char> used(lines.size(), 0);
  std::vector<PositionCluster> clusters;
  auto members_near = [&](const Eigen::Vector3d& p) {
    std::vector<int> m;
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (!used[i] && distance_to_line(lines[i], p, slack) <= radius) m.push_back(static_cast<int>(i));
    return m;
  };
  // A candidate's support only falls as lines are taken, so its last count bounds it: one that
  // cannot beat the best so far (more support, or as much and a better kind, as the full scan
  // picks) is not counted again. The choice is the full scan's; the scan is O(lines³) otherwise.
  std::vector<int> upper(cands.size(), std::numeric_limits<int>::max());
  auto count_near = [&](const Eigen::Vector3d& p) {
    int n = 0;
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (!used[i] && distance_to_line(lines[i], p, slack) <= radius) ++n;
    return n;
  };
  while (true) {
    int best = -1, best_support = 0, best_kind = 0;
    for (std::size_t c = 0; c < cands.size(); ++c) {
      if (upper[c] < best_support || (upper[c] == best_support && (best_support == 0 || cands[c].kind <= best_kind))) continue;
      const int s = count_near(cands[c].p);
      upper[c] = s;
      if (s > best_support || (s == best_support && s > 0 && cands[c].kind > best_kind)) {
        best = static_cast<int>(c);
        best_support = s;
        best_kind = cands[c].kind;
      }
    }
    if (best < 0 || best_support == 0) break;
    const Eigen::Vector3d seed = cands[best].p;
    std::vector<int> members = members_near(seed);
    auto as_ptrs = [&](const std::vector<int>& ids) {
      std::vector<const VoteLine*> p;
      for (int i : ids) p.push_back(&lines[i]);
      return p;
    };
    Eigen::Vector3d t = solve_translation(as_ptrs(members), seed);
    std::vector<int> again = members_near(t);
    if (!again.empty() && again.size() >= members.size()) members = again;
    PositionCluster cl;
    // The cluster's own rotation, then its lines under it.
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    for (int i : members) {
      const Vote& v = votes[lines[i].vote];
      const int s = closest_symmetry(peak.R_CO, v.R_CO, model.symmetries);
      sum += model.symmetries.empty() ? v.R_CO : Eigen::Matrix3d(v.R_CO * model.symmetries[s]);
    }
    cl.R_CO = nearest_rotation(sum);
    std::vector<VoteLine> refit;
    for (int i : members) {
      const Vote& v = votes[lines[i].vote];
      VoteLine l = vote_line(v, lines[i].vote, rotation_for_vote(cl.R_CO, v, model), model, scene, slack);
      refit.push_back(l.valid ? std::move(l) : lines[i]);
    }
    std::vector<const VoteLine*> refit_ptrs;
    for (const auto& l : refit) refit_ptrs.push_back(&l);
    t = solve_translation(refit_ptrs, t);
    Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
    for (const auto& l : refit) AtA += l.A.transpose() * l.A;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(AtA);
    cl.determined = es.eigenvalues()[0] > 0.01;
    if (!cl.determined) {
      // Remaining freedom along one line: bound it by the members' rectangle bounds, take the middle.
      const Eigen::Vector3d f = es.eigenvectors().col(0).normalized();
      double lo = -kInf, hi = kInf, mid_sum = 0.0;
      int n_par = 0;
      for (const VoteLine& l : refit) {
        if (l.is_point() || std::abs(l.direction_C.dot(f)) < 0.9) continue;
        const double off = (l.point_C - t).dot(f), sc = l.direction_C.dot(f);
        double a = off + l.s_min * sc, b = off + l.s_max * sc;
        if (a > b) std::swap(a, b);
        lo = std::max(lo, a);
        hi = std::min(hi, b);
        mid_sum += 0.5 * (a + b);
        ++n_par;
      }
      double mid = 0.0;
      if (n_par > 0) {
        if (lo <= hi)
          mid = 0.5 * (lo + hi);
        else {
          mid = mid_sum / n_par;
          lo = hi = mid;
        }
      } else {
        lo = hi = 0.0;
      }
      t += mid * f;
      cl.free_direction_C = f;
      cl.s_min = lo - mid;
      cl.s_max = hi - mid;
    }
    cl.t_CO = t;
    for (int i : members) {
      cl.votes.push_back(lines[i].vote);
      used[i] = 1;
    }
    clusters.push_back(std::move(cl));
  }
  if (!clusters.empty()) clusters.front().invalid_votes = invalid;
  return clusters;
}

}  // namespace binpick::recognition
