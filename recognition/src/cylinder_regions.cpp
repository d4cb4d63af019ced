// Cylindrical regions from the pixels the planes left: connected sets whose normals turn smoothly;
// the axis is the direction all normals are perpendicular to (smallest eigenvector of their
// scatter), radius and axis position come from a circle fit in the plane ⊥ axis.
#include "features_avx2.hpp"
#include "features_detail.hpp"
#include "simd_level.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace binpick::recognition::detail {

namespace {

constexpr double kNeighbourMaxTurn = 0.2;               // rad between adjacent normals inside one region
constexpr double kMinNormalSpread = 0.01;               // variance of normals across the axis (≈ 20° arc)
constexpr double kMaxOffAxisRatio = 0.25;               // normals must lie near one great circle
constexpr double kMinRadius = 0.005, kMaxRadius = 0.1;  // m
constexpr double kMinRadialAgreement = 0.9;             // mean |normal · radial direction|
constexpr double kMinInlierFraction = 0.7;
constexpr double kMaxRmsFraction = 0.5;       // of plane_distance_tol
constexpr double kThinPlaneHalfWidth = 0.01;  // m
constexpr int kFitSamples = 600;              // points enough for the start and the trimming rounds

struct CircleFit {
  double cx = 0, cy = 0, r = 0, rms = 0;
  bool ok = false;
};

CircleFit fit_circle(const std::vector<Eigen::Vector2d>& q) {
  CircleFit f;
  const std::size_t n = q.size();
  if (n < 3) return f;
  // Algebraic (Kåsa) fit: x² + y² + D x + E y + F = 0, then Gauss-Newton on geometric distances.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p : q) {
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    A.noalias() += row * row.transpose();
    b -= row * p.squaredNorm();
  }
  const Eigen::Vector3d s = A.ldlt().solve(b);
  double cx = -0.5 * s(0), cy = -0.5 * s(1);
  double r2 = cx * cx + cy * cy - s(2);
  if (!(r2 > 0.0) || !std::isfinite(r2)) return f;
  double r = std::sqrt(r2);
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const auto& p : q) {
      const double dx = p.x() - cx, dy = p.y() - cy;
      const double d = std::sqrt(dx * dx + dy * dy);
      if (!(d > 1e-12)) continue;
      const Eigen::Vector3d J(-dx / d, -dy / d, -1.0);
      const double res = d - r;
      JtJ.noalias() += J * J.transpose();
      Jtr += J * res;
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) return f;
    cx += step(0);
    cy += step(1);
    r += step(2);
    if (step.norm() < 1e-8) break;  // only the start of refine_cylinder()
  }
  double ss = 0.0;
  for (const auto& p : q) {
    const double dx = p.x() - cx, dy = p.y() - cy;
    const double res = std::sqrt(dx * dx + dy * dy) - r;  // hypot's overflow care is not needed here
    ss += res * res;
  }
  f.cx = cx;
  f.cy = cy;
  f.r = std::abs(r);
  f.rms = std::sqrt(ss / static_cast<double>(n));
  f.ok = std::isfinite(f.rms);
  return f;
}

// Axis of a set of normals: the direction they are all perpendicular to. False when the normals do
// not span an arc wide enough, or do not lie near one great circle.
bool normals_axis(const Cloud& cloud, const std::vector<int>& px, Eigen::Vector3d& axis, Eigen::Vector3d& a1) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i : px) {
    const Eigen::Vector3d n = cloud.normals[i].cast<double>();
    S.noalias() += n * n.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S / static_cast<double>(px.size()));
  if (es.info() != Eigen::Success) return false;
  const Eigen::Vector3d lambda = es.eigenvalues();
  if (lambda(1) < kMinNormalSpread || lambda(0) > kMaxOffAxisRatio * lambda(1)) return false;
  axis = es.eigenvectors().col(0).normalized();
  a1 = es.eigenvectors().col(2).normalized();
  return true;
}

// Gauss-Newton on the geometric distances |(p - c)⊥| - r over the axis direction (2 DoF), the axis
// position (2 DoF) and the radius. Returns false when it diverges.
bool refine_cylinder(const Cloud& cloud, const std::vector<int>& px, Eigen::Vector3d& axis, Eigen::Vector3d& c, double& r) {
#if defined(BINPICK_FEATURES_AVX2)
  const bool wide = simd_level() >= SimdLevel::kAvx2;
#else
  constexpr bool wide = false;
#endif
  using Vector5d = Eigen::Matrix<double, 5, 1>;
  using Matrix5d = Eigen::Matrix<double, 5, 5>;
  for (int it = 0; it < 10; ++it) {
    Eigen::Vector3d a1, a2;
    a1 = axis.cross(std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
    a2 = axis.cross(a1);
    // Normal equations summed by hand (upper triangle, 15 terms): Eigen's rankUpdate on a 5×5 is
    // not inlined and cost most of the feature stage. w·a1 and w·a2 are the components of w ⊥ axis,
    // so e·a1 = (w·a1)/ρ without forming w⊥.
    double A[15] = {};
    double g[5] = {};
    const double ax = axis.x(), ay = axis.y(), az = axis.z();
    const double b1x = a1.x(), b1y = a1.y(), b1z = a1.z(), b2x = a2.x(), b2y = a2.y(), b2z = a2.z();
#if defined(BINPICK_FEATURES_AVX2)
    if (wide)
      avx2::cylinder_normal_equations(cloud.points.data()->data(), px.data(), px.size(), axis.data(), a1.data(), a2.data(),
                                      c.data(), r, A, g);
#endif
    const std::size_t scalar_points = wide ? 0 : px.size();  // the portable loop, when it runs
    for (std::size_t q = 0; q < scalar_points; ++q) {
      const int i = px[q];
      const Eigen::Vector3f& p = cloud.points[i];
      const double wx = p.x() - c.x(), wy = p.y() - c.y(), wz = p.z() - c.z();
      const double wa = wx * ax + wy * ay + wz * az;
      const double w1 = wx * b1x + wy * b1y + wz * b1z, w2 = wx * b2x + wy * b2y + wz * b2z;
      const double rho2 = w1 * w1 + w2 * w2;
      if (!(rho2 > 1e-18)) continue;
      const double rho = std::sqrt(rho2), inv_rho = 1.0 / rho;
      const double ea1 = w1 * inv_rho, ea2 = w2 * inv_rho;
      const double J[5] = {-wa * ea1, -wa * ea2, -ea1, -ea2, -1.0};
      const double res = rho - r;
      int k = 0;
      for (int a = 0; a < 5; ++a) {
        g[a] += J[a] * res;
        for (int b = a; b < 5; ++b) A[k++] += J[a] * J[b];
      }
    }
    Matrix5d JtJ;
    Vector5d Jtr;
    for (int a = 0, k = 0; a < 5; ++a) {
      Jtr(a) = g[a];
      for (int b = a; b < 5; ++b, ++k) JtJ(a, b) = JtJ(b, a) = A[k];
    }
    const Vector5d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) return false;
    axis = (axis + step(0) * a1 + step(1) * a2).normalized();
    c += step(2) * a1 + step(3) * a2;
    r += step(4);
    // 10 nm / 10 nrad: far below the range noise; a tighter bound only added iterations.
    if (step.norm() < 1e-8) break;
  }
  return std::isfinite(r) && r > 0.0;
}

// Distances of the pixels to the cylinder surface.
void surface_residuals(const Cloud& cloud, const std::vector<int>& px, const Eigen::Vector3d& axis, const Eigen::Vector3d& c,
                       double r, std::vector<double>& res) {
  res.clear();
  for (int i : px) {
    const Eigen::Vector3d w = cloud.points[i].cast<double>() - c;
    res.push_back(std::abs((w - w.dot(axis) * axis).norm() - r));
  }
}

// Fits a cylinder to the component `px`: axis from the normals, circle in the plane ⊥ axis, then a
// full geometric refinement, trimming points off the surface (crease pixels, a few pixels of an
// adjacent face) at 3 robust sigmas. On success `inliers` holds the kept pixels.
bool fit_cylinder(const Cloud& cloud, const CameraIntrinsics& K, const RecognitionParams& params, const std::vector<int>& px,
                  std::vector<int>& inliers, std::vector<Eigen::Vector2d>& q, std::vector<double>& res, SceneCylinder& cyl) {
  Eigen::Vector3d axis, a1;
  if (!normals_axis(cloud, px, axis, a1)) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : px) mean += cloud.points[i].cast<double>();
  mean /= static_cast<double>(px.size());
  const Eigen::Vector3d a2 = axis.cross(a1);
  // The start (circle) and the trimming rounds work on an even subsample of a large component;
  // only the last refinement, which starts near its optimum, runs over every inlier.
  std::vector<int> sub;
  const auto subsample = [&sub](const std::vector<int>& from) -> const std::vector<int>& {
    if (from.size() <= static_cast<std::size_t>(kFitSamples)) return from;
    sub.clear();
    const double step = static_cast<double>(from.size()) / kFitSamples;
    for (int k = 0; k < kFitSamples; ++k) sub.push_back(from[static_cast<std::size_t>(k * step)]);
    return sub;
  };
  q.clear();
  for (int i : subsample(px)) {
    const Eigen::Vector3d d = cloud.points[i].cast<double>() - mean;
    q.emplace_back(d.dot(a1), d.dot(a2));
  }
  const CircleFit circle = fit_circle(q);
  if (!circle.ok || circle.r > 4.0 * kMaxRadius) return false;
  Eigen::Vector3d c = mean + circle.cx * a1 + circle.cy * a2;
  double r = circle.r;

  inliers = px;
  for (int round = 0; round < 2; ++round) {
    if (!refine_cylinder(cloud, subsample(inliers), axis, c, r)) return false;
    surface_residuals(cloud, inliers, axis, c, r, res);
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double keep = std::max(3.0 * 1.4826 * sorted[sorted.size() / 2], 1e-4);
    std::vector<int> next;
    next.reserve(inliers.size());
    for (std::size_t k = 0; k < inliers.size(); ++k)
      if (res[k] <= keep) next.push_back(inliers[k]);
    inliers.swap(next);
    if (inliers.size() < kMinInlierFraction * px.size() || static_cast<int>(inliers.size()) < params.min_region_pixels)
      return false;
  }
  if (!refine_cylinder(cloud, inliers, axis, c, r)) return false;
  surface_residuals(cloud, inliers, axis, c, r, res);
  double ss = 0.0;
  for (double e : res) ss += e * e;
  const double rms = std::sqrt(ss / static_cast<double>(res.size()));
  if (r < kMinRadius || r > kMaxRadius || rms > kMaxRmsFraction * params.plane_distance_tol) return false;

  double agreement = 0.0, area = 0.0, tmin = 1e30, tmax = -1e30;
  const double ifxy = 1.0 / (K.fx * K.fy);
  for (int i : inliers) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const Eigen::Vector3d n = cloud.normals[i].cast<double>();
    const Eigen::Vector3d w = p - c;
    const double t = w.dot(axis);
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
    const Eigen::Vector3d radial = (w - t * axis).normalized();
    const Eigen::Vector3d n_perp = n - n.dot(axis) * axis;
    const double len = n_perp.norm();
    if (len > 1e-9) agreement += std::abs(radial.dot(n_perp)) / len;
    const double cos_incidence = std::max(0.1, std::abs(n.dot(p)) / p.norm());
    area += p.z() * p.z() * ifxy / cos_incidence;
  }
  if (agreement / static_cast<double>(inliers.size()) < kMinRadialAgreement) return false;

  Eigen::Index big;
  axis.cwiseAbs().maxCoeff(&big);
  const double sign = axis(big) < 0.0 ? -1.0 : 1.0;
  cyl.axis_C = sign * axis;
  cyl.center_C = c + 0.5 * (tmin + tmax) * axis;
  cyl.radius = r;
  cyl.half_length = 0.5 * (tmax - tmin);
  cyl.area = area;
  cyl.rms = rms;
  cyl.pixel_count = static_cast<int>(inliers.size());
  return true;
}

}  // namespace

std::vector<SceneCylinder> extract_cylinders(const Cloud& cloud, const CameraIntrinsics& K, const RecognitionParams& params,
                                             std::vector<ScenePlane>& planes, std::vector<int>& label) {
  std::vector<SceneCylinder> cylinders;
  const int W = cloud.width, H = cloud.height, N = W * H;
  const int P = static_cast<int>(planes.size());
  const PixelIndexer pix(W, H);
  if (params.cylinders) {
    // Planes narrower than this may be strips of a cylinder cut by the plane angle tolerance.
    std::vector<char> thin(static_cast<std::size_t>(P), 0);
    for (int p = 0; p < P; ++p) thin[p] = planes[p].rect_half_v < kThinPlaneHalfWidth;
    const float ifx = static_cast<float>(1.0 / K.fx);
    const float cos_turn = static_cast<float>(std::cos(kNeighbourMaxTurn));
    // The label first: most pixels belong to a wide plane, and the scan over the whole image then
    // never reads their normals.
    const auto candidate = [&](int i) { return (label[i] < 0 || thin[label[i]]) && cloud.has_normal(i); };
    static thread_local ImageBuffer<char> seen;  // reused between frames (see features.cpp)
    static thread_local std::vector<int> queue;
    seen.assign(static_cast<std::size_t>(N), 0);
    std::vector<int> inliers;
    queue.reserve(static_cast<std::size_t>(N));
    std::vector<Eigen::Vector2d> q;
    std::vector<double> scratch;
    std::vector<std::vector<int>> members;
    for (int s = 0; s < N; ++s) {
      if (seen[s] || !candidate(s)) continue;
      queue.clear();
      queue.push_back(s);
      seen[s] = 1;
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const int i = queue[head];
        const int v = pix.row(i), u = i - v * W;
        const float tol = jump_tolerance(cloud.points[i].z(), ifx, 1);
        const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < W ? i + 1 : -1, v > 0 ? i - W : -1, v + 1 < H ? i + W : -1};
        for (int j : nb) {
          if (j < 0 || seen[j] || !candidate(j)) continue;
          if (std::abs(cloud.points[j].z() - cloud.points[i].z()) >= tol) continue;
          if (cloud.normals[j].dot(cloud.normals[i]) < cos_turn) continue;
          seen[j] = 1;
          queue.push_back(j);
        }
      }
      if (static_cast<int>(queue.size()) < params.min_region_pixels) continue;
      SceneCylinder cyl;
      if (!fit_cylinder(cloud, K, params, queue, inliers, q, scratch, cyl)) continue;
      cylinders.push_back(cyl);
      members.push_back(inliers);
    }
    // A thin plane mostly covered by a cylinder was a strip of it: drop the plane.
    std::vector<int> taken(static_cast<std::size_t>(P), 0);
    for (const auto& m : members)
      for (int i : m)
        if (label[i] >= 0) ++taken[label[i]];
    std::vector<int> plane_map(static_cast<std::size_t>(P), -1);
    std::vector<ScenePlane> kept;
    for (int p = 0; p < P; ++p) {
      if (thin[p] && 2 * taken[p] >= planes[p].pixel_count) continue;
      plane_map[p] = static_cast<int>(kept.size());
      kept.push_back(planes[p]);
    }
    for (int i = 0; i < N; ++i) label[i] = label[i] >= 0 ? plane_map[label[i]] : -1;
    const int first = static_cast<int>(kept.size());
    for (std::size_t c = 0; c < members.size(); ++c)
      for (int i : members[c])
        if (label[i] < 0) label[i] = first + static_cast<int>(c);
    planes.swap(kept);
  } else {
    for (int i = 0; i < N; ++i) label[i] = std::max(label[i], -1);
  }
  return cylinders;
}

}  // namespace binpick::recognition::detail
