// Planar regions of an organized cloud, CAPE/PEAC-like: 8×8 blocks are fitted first and the flattest
// ones seed pixel-wise region growing (normal test against the region's plane, distance test to
// it, no depth jump between neighbours); boundary pixels whose smoothed normals are unreliable are
// then given to the nearest adjacent plane, and adjacent coplanar regions are merged.
#include "features_detail.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace binpick::recognition::detail {

namespace {

constexpr double kMinBlockFill = 0.75;
// A grown region whose surface bends more than this (1/m, i.e. radius of curvature < ~80 mm) is a
// strip of a curved surface, not a plane: it is handed to the cylinder stage.
constexpr double kMaxPlaneCurvature = 12.0;
constexpr double kMinCurvatureF = 30.0;
constexpr int kCurvatureSamples = 3000;

struct Region {
  Moments m;
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  double tol = 0.0;  // distance test, tightened to the region's own noise once it has been refitted
};

// Distance tolerance of a region of the given plane-fit RMS: a few sigmas of its own noise, so the
// boundary of a steep face does not swallow the neighbouring face's first pixels.
double region_tolerance(double rms, double dist_tol) { return std::clamp(4.0 * rms, 0.1 * dist_tol, dist_tol); }

struct Seed {
  double mse = 0.0;
  int block = 0;
  Eigen::Vector3d n;
  double d = 0.0;
};

// Orthonormal basis (e1, e2) of the plane ⊥ n.
void plane_basis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  e1 = n.cross(a).normalized();
  e2 = n.cross(e1);
}

// Is the region a strip of a curved surface? The points' height over the plane is fitted with a
// quadric h = A x² + B xy + C y² + D x + E y + F; the region is curved when the larger principal
// curvature exceeds kMaxPlaneCurvature and the quadratic terms are significant (F-test), so range
// noise on a small flat patch is not mistaken for curvature. Points, not normals, are used: the
// box-smoothed normals flatten out near occluding contours and bend near creases.
bool is_curved(const Cloud& cloud, const int* px, int count, const Eigen::Vector3d& n, double d, const Eigen::Vector3d& c) {
  if (count < 12) return false;
  // A few thousand points decide the test as well as all of a floor's 300k.
  const int stride = std::max(1, count / kCurvatureSamples);
  Eigen::Vector3d e1, e2;
  plane_basis(n, e1, e2);
  // Scale coordinates to ~1 for conditioning.
  double scale = 0.0;
  for (int k = 0; k < count; k += stride) {
    const Eigen::Vector3d q = cloud.points[px[k]].cast<double>() - c;
    scale = std::max(scale, std::max(std::abs(q.dot(e1)), std::abs(q.dot(e2))));
  }
  if (!(scale > 0.0)) return false;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  // Normal equations summed by hand (upper triangle, 21 terms): Eigen's 6×6 rankUpdate is not
  // inlined and was a visible share of the plane stage.
  double A[21] = {};
  double g[6] = {};
  double shh = 0.0;
  int used = 0;
  const double inv_scale = 1.0 / scale;
  for (int k = 0; k < count; k += stride, ++used) {
    const Eigen::Vector3d p = cloud.points[px[k]].cast<double>();
    const Eigen::Vector3d q = p - c;
    const double x = q.dot(e1) * inv_scale, y = q.dot(e2) * inv_scale, h = n.dot(p) - d;
    const double row[6] = {x * x, x * y, y * y, x, y, 1.0};
    int t = 0;
    for (int a = 0; a < 6; ++a) {
      g[a] += row[a] * h;
      for (int b = a; b < 6; ++b) A[t++] += row[a] * row[b];
    }
    shh += h * h;
  }
  Eigen::Matrix<double, 6, 6> M;
  Vector6d rhs;
  for (int a = 0, t = 0; a < 6; ++a) {
    rhs(a) = g[a];
    for (int b = a; b < 6; ++b, ++t) M(a, b) = M(b, a) = A[t];
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(M);
  if (ldlt.info() != Eigen::Success) return false;
  const Vector6d coef = ldlt.solve(rhs);
  if (!coef.allFinite()) return false;
  const double sse_quad = std::max(0.0, shh - coef.dot(rhs));
  const double sse_plane = shh;  // the plane is already the least-squares plane of these points
  const double f_stat = ((sse_plane - sse_quad) / 3.0) / std::max(sse_quad / (used - 6), 1e-30);
  const double s2 = scale * scale;
  const double kxx = 2.0 * coef(0) / s2, kyy = 2.0 * coef(2) / s2, kxy = coef(1) / s2;
  const double mean = 0.5 * (kxx + kyy), half = 0.5 * (kxx - kyy);
  const double kappa = std::abs(mean) + std::sqrt(half * half + kxy * kxy);
  return kappa > kMaxPlaneCurvature && f_stat > kMinCurvatureF;
}

}  // namespace

Eigen::Matrix3d Moments::covariance() const {
  const Eigen::Vector3d c = centroid();
  Eigen::Matrix3d C;
  C(0, 0) = sxx / n - c.x() * c.x();
  C(0, 1) = sxy / n - c.x() * c.y();
  C(0, 2) = sxz / n - c.x() * c.z();
  C(1, 1) = syy / n - c.y() * c.y();
  C(1, 2) = syz / n - c.y() * c.z();
  C(2, 2) = szz / n - c.z() * c.z();
  C(1, 0) = C(0, 1);
  C(2, 0) = C(0, 2);
  C(2, 1) = C(1, 2);
  return C;
}

bool fit_plane(const Moments& m, Eigen::Vector3d& normal, double& offset, Eigen::Vector3d& centroid, double& mse,
               bool closed_form) {
  if (m.n < 3.0) return false;
  centroid = m.centroid();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  if (closed_form)
    es.computeDirect(m.covariance());
  else
    es.compute(m.covariance());
  if (es.info() != Eigen::Success) return false;
  if (!(es.eigenvalues()(1) > 1e-12)) return false;  // a line or a point: no unique plane
  normal = es.eigenvectors().col(0);
  if (normal.dot(centroid) > 0.0) normal = -normal;
  offset = normal.dot(centroid);
  mse = std::max(0.0, es.eigenvalues()(0));
  return std::isfinite(offset);
}

void measure_planes(std::vector<ScenePlane>& planes, const std::vector<int>& label, const CameraIntrinsics& K) {
  const int W = K.width, H = K.height;
  const int P = static_cast<int>(planes.size());
  for (ScenePlane& plane : planes) {
    plane.area = 0.0;
    plane.pixel_count = 0;
  }
  // Area: a pixel's footprint on its plane is z²/(fx·fy·|n·ray|) with z = offset/(n·ray). Summed
  // over runs of one label along a row, so the per-plane bookkeeping happens once per run.
  const double ifxy = 1.0 / (K.fx * K.fy);
  std::vector<double> ray_x(static_cast<std::size_t>(W));
  for (int u = 0; u < W; ++u) ray_x[u] = (u - K.cx) / K.fx;
  std::vector<std::vector<std::array<int, 3>>> rows(planes.size());  // (v, u_min, u_max)
  for (int v = 0; v < H; ++v) {
    const double rv = (v - K.cy) / K.fy;
    const int* row = label.data() + static_cast<std::size_t>(v) * W;
    for (int u = 0; u < W;) {
      const int id = row[u];
      if (id < 0 || id >= P) {
        ++u;
        continue;
      }
      ScenePlane& plane = planes[id];
      const double nx = plane.normal_C.x(), base = plane.normal_C.y() * rv + plane.normal_C.z();
      double s = 0.0;
      int end = u;
      for (;;) {
        const double nr = std::min(-0.05, nx * ray_x[end] + base);  // n·ray < 0 seen from the front
        s += 1.0 / (nr * nr * std::abs(nr));
        ++end;
        if (end >= W || row[end] != id) break;
      }
      plane.area += plane.offset * plane.offset * ifxy * s;
      plane.pixel_count += end - u;
      auto& rr = rows[id];
      if (rr.empty() || rr.back()[0] != v)
        rr.push_back({v, u, end - 1});
      else
        rr.back()[2] = end - 1;
      u = end;
    }
  }

  std::vector<Eigen::Vector2d> pts;
  for (std::size_t id = 0; id < planes.size(); ++id) {
    ScenePlane& plane = planes[id];
    if (plane.pixel_count == 0) continue;
    // The region's pixel centres, intersected with the plane: a projective map keeps straight image
    // rows straight, so each row's two end pixels carry its convex hull. The true edge lies about
    // half a pixel footprint beyond the outermost centres.
    Eigen::Vector3d e1, e2;
    plane_basis(plane.normal_C, e1, e2);
    pts.clear();
    for (const auto& [v, u0, u1] : rows[id]) {
      for (const int u : {u0, u1}) {
        const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
        const double nr = plane.normal_C.dot(ray);
        if (!(nr < -1e-3)) continue;
        const Eigen::Vector3d q = ray * (plane.offset / nr) - plane.centroid_C;
        pts.emplace_back(q.dot(e1), q.dot(e2));
      }
    }
    const Rect2 rect = min_area_rectangle(pts);
    Eigen::Vector3d axis_u = rect.axis_u.x() * e1 + rect.axis_u.y() * e2;
    Eigen::Index k;
    axis_u.cwiseAbs().maxCoeff(&k);
    if (axis_u(k) < 0.0) axis_u = -axis_u;
    plane.rect_center_C = plane.centroid_C + rect.center.x() * e1 + rect.center.y() * e2;
    plane.rect_axis_u_C = axis_u.normalized();
    plane.rect_axis_v_C = plane.normal_C.cross(plane.rect_axis_u_C);
    const double half_footprint = 0.5 * std::sqrt(plane.area / plane.pixel_count);
    plane.rect_half_u = rect.half_u + half_footprint;
    plane.rect_half_v = rect.half_v + half_footprint;
  }
}

std::vector<ScenePlane> extract_planes(const Cloud& cloud, const CameraIntrinsics& K, const RecognitionParams& params,
                                       int normal_half_window, std::vector<int>& label, int block) {
  const int W = cloud.width, H = cloud.height;
  const int N = W * H;
  label.assign(static_cast<std::size_t>(N), kFree);
  const PixelIndexer pix(W, H);
  const float ifx = static_cast<float>(1.0 / K.fx);
  const double cos_tol = std::cos(params.plane_angle_tol);
  const double dist_tol = params.plane_distance_tol;

  // 1. Block fits: the seeds, flattest first.
  const int bw = W / block, bh = H / block;
  std::vector<Seed> seeds;
  seeds.reserve(static_cast<std::size_t>(bw) * bh);
  std::vector<Seed> blocks;
  blocks.reserve(static_cast<std::size_t>(bw) * bh);
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      Moments m;
      for (int v = by * block; v < (by + 1) * block; ++v)
        for (int u = bx * block; u < (bx + 1) * block; ++u)
          if (cloud.has_normal(v * W + u)) m.add(cloud.points[v * W + u]);
      if (m.n < kMinBlockFill * block * block) continue;
      Seed s;
      Eigen::Vector3d c;
      if (!fit_plane(m, s.n, s.d, c, s.mse, true)) continue;
      s.block = by * bw + bx;
      blocks.push_back(s);
    }
  }
  // Flat enough to seed: within half the distance tolerance, or, on a sensor noisier than that,
  // within twice the typical block RMS (the median block is a flat one in a bin scene), never
  // beyond the distance tolerance itself.
  double max_block_mse = 0.25 * dist_tol * dist_tol;
  if (!blocks.empty()) {
    std::vector<double> mse(blocks.size());
    for (std::size_t k = 0; k < blocks.size(); ++k) mse[k] = blocks[k].mse;
    std::nth_element(mse.begin(), mse.begin() + mse.size() / 2, mse.end());
    max_block_mse = std::clamp(4.0 * mse[mse.size() / 2], max_block_mse, dist_tol * dist_tol);
  }
  for (const Seed& s : blocks)
    if (s.mse <= max_block_mse) seeds.push_back(s);
  std::sort(seeds.begin(), seeds.end(),
            [](const Seed& a, const Seed& b) { return a.mse != b.mse ? a.mse < b.mse : a.block < b.block; });

  // 2. Region growing. `order` holds every region's pixels, one contiguous run per region.
  // `growable` (free and with a normal) is the first test on every neighbour, most of which are
  // already taken: one byte per pixel stays in cache where the label and the normal do not.
  static thread_local ImageBuffer<int> order;  // reused between frames (see features.cpp)
  static thread_local std::vector<std::uint8_t> growable;
  order.clear();
  order.reserve(static_cast<std::size_t>(N));
  growable.resize(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) growable[i] = cloud.has_normal(i) ? 1 : 0;
  std::vector<Region> regions;
  // Float tests in the hot loop (n·p ≈ 1 m keeps ~0.1 µm resolution).
  const float cos_tol_f = static_cast<float>(cos_tol);
  Eigen::Vector3f nf;
  float df = 0.0f, tolf = 0.0f;
  const auto sync = [&](const Region& r) {
    nf = r.n.cast<float>();
    df = static_cast<float>(r.d);
    tolf = static_cast<float>(r.tol);
  };
  const auto accept = [&](int j, const Region&) {
    return cloud.normals[j].dot(nf) > cos_tol_f && std::abs(nf.dot(cloud.points[j]) - df) < tolf;
  };
  for (const Seed& seed : seeds) {
    const int bx = seed.block % bw, by = seed.block / bw;
    int free = 0;
    for (int v = by * block; v < (by + 1) * block; ++v)
      for (int u = bx * block; u < (bx + 1) * block; ++u) free += label[v * W + u] == kFree;
    if (free < block * block / 2) continue;

    const int rid = static_cast<int>(regions.size());
    const std::size_t start = order.size();
    Region r;
    r.n = seed.n;
    r.d = seed.d;
    r.tol = dist_tol;
    sync(r);
    for (int v = by * block; v < (by + 1) * block; ++v) {
      for (int u = bx * block; u < (bx + 1) * block; ++u) {
        const int i = v * W + u;
        if (growable[i] && accept(i, r)) {
          label[i] = rid;
          growable[i] = 0;
          order.push_back(i);
          r.m.add(cloud.points[i]);
        }
      }
    }
    double fitted_at = r.m.n;
    for (std::size_t head = start; head < order.size(); ++head) {
      const int i = order[head];
      const int v = pix.row(i), u = i - v * W;
      const float tol = jump_tolerance(cloud.points[i].z(), ifx, 1);
      const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < W ? i + 1 : -1, v > 0 ? i - W : -1, v + 1 < H ? i + W : -1};
      for (int j : nb) {
        if (j < 0 || !growable[j]) continue;
        if (std::abs(cloud.points[j].z() - cloud.points[i].z()) >= tol || !accept(j, r)) continue;
        label[j] = rid;
        growable[j] = 0;
        order.push_back(j);
        r.m.add(cloud.points[j]);
      }
      if (r.m.n >= 2.0 * fitted_at) {
        Eigen::Vector3d n, c;
        double d, mse;
        if (fit_plane(r.m, n, d, c, mse)) {
          r.n = n;
          r.d = d;
          if (r.m.n >= 4.0 * params.min_region_pixels) r.tol = region_tolerance(std::sqrt(mse), dist_tol);
          sync(r);
        }
        fitted_at = r.m.n;
      }
    }
    const int count = static_cast<int>(order.size() - start);
    Eigen::Vector3d c;
    double mse = 0.0;
    const bool fitted = count >= params.min_region_pixels && fit_plane(r.m, r.n, r.d, c, mse);
    int release = kFree;
    if (fitted && is_curved(cloud, order.data() + start, count, r.n, r.d, c)) release = kCurved;
    if (!fitted || release == kCurved) {
      for (std::size_t k = start; k < order.size(); ++k) {
        label[order[k]] = release;
        growable[order[k]] = release == kFree ? 1 : 0;  // every pixel taken had a normal
      }
      order.resize(start);
      continue;
    }
    r.tol = region_tolerance(std::sqrt(mse), dist_tol);
    regions.push_back(r);
  }

  // 3. Boundary pixels (smoothed normals bend there) go to the nearest adjacent plane within the
  // distance tolerance, one synchronous ring per pass, as far as the normal window reaches.
  {
    static thread_local ImageBuffer<int> stamp;
    static thread_local std::vector<int> frontier, next;
    stamp.assign(static_cast<std::size_t>(N), -1);
    frontier.clear();
    std::vector<std::pair<int, int>> assign;
    for (int v = 0; v < H; ++v)
      for (int u = 0, i = v * W; u < W; ++u, ++i) {
        if (label[i] != kFree || !cloud.valid(i)) continue;
        if ((u > 0 && label[i - 1] >= 0) || (u + 1 < W && label[i + 1] >= 0) || (v > 0 && label[i - W] >= 0) ||
            (v + 1 < H && label[i + W] >= 0)) {
          frontier.push_back(i);
          stamp[i] = 0;
        }
      }
    const int passes = 2 * normal_half_window + 1;
    for (int pass = 0; pass < passes && !frontier.empty(); ++pass) {
      assign.clear();
      for (int i : frontier) {
        const int v = pix.row(i), u = i - v * W;
        const Eigen::Vector3d p = cloud.points[i].cast<double>();
        const float tol = jump_tolerance(cloud.points[i].z(), ifx, 1);
        const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < W ? i + 1 : -1, v > 0 ? i - W : -1, v + 1 < H ? i + W : -1};
        int best = -1;
        double best_dist = dist_tol;
        for (int j : nb) {
          if (j < 0 || label[j] < 0 || std::abs(cloud.points[j].z() - cloud.points[i].z()) >= tol) continue;
          const Region& r = regions[label[j]];
          const double dist = std::abs(r.n.dot(p) - r.d);
          if (dist >= r.tol) continue;
          if (dist < best_dist || (dist == best_dist && best >= 0 && label[j] < best)) {
            best_dist = dist;
            best = label[j];
          }
        }
        if (best >= 0) assign.emplace_back(i, best);
      }
      next.clear();
      for (const auto& [i, r] : assign) {
        label[i] = r;
        regions[r].m.add(cloud.points[i]);
      }
      for (const auto& [i, r] : assign) {
        const int v = pix.row(i), u = i - v * W;
        const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < W ? i + 1 : -1, v > 0 ? i - W : -1, v + 1 < H ? i + W : -1};
        for (int j : nb) {
          if (j < 0 || label[j] != kFree || !cloud.valid(j) || stamp[j] == pass + 1) continue;
          stamp[j] = pass + 1;
          next.push_back(j);
        }
      }
      frontier.swap(next);
    }
  }

  // 4. Merge adjacent coplanar regions (growth can stop inside one face when a seed plane was off).
  const int R = static_cast<int>(regions.size());
  std::vector<int> parent(static_cast<std::size_t>(R));
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  {
    std::vector<std::uint64_t> pairs;
    const auto consider = [&](int i, int j) {
      const int a = label[i], b = label[j];
      if (a < 0 || b < 0 || a == b) return;
      if (std::abs(cloud.points[i].z() - cloud.points[j].z()) >= jump_tolerance(cloud.points[i].z(), ifx, 1)) return;
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      if (pairs.empty() || pairs.back() != key) pairs.push_back(key);
    };
    // Most pixels are inside one region or in none: only a pixel of a plane whose right or lower
    // neighbour holds another plane reaches consider() (same pairs, and they are sorted below).
    for (int v = 0; v < H; ++v) {
      const int* row = label.data() + static_cast<std::size_t>(v) * W;
      const int* below = v + 1 < H ? row + W : nullptr;
      for (int u = 0; u < W; ++u) {
        const int a = row[u];
        if (a < 0) continue;
        const int i = v * W + u;
        if (u + 1 < W && row[u + 1] != a && row[u + 1] >= 0) consider(i, i + 1);
        if (below != nullptr && below[u] != a && below[u] >= 0) consider(i, i + W);
      }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    for (const std::uint64_t key : pairs) {
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      const Region& ra = regions[a];
      const Region& rb = regions[b];
      if (ra.n.dot(rb.n) < cos_tol) continue;
      if (std::abs(ra.n.dot(rb.m.centroid()) - ra.d) > dist_tol || std::abs(rb.n.dot(ra.m.centroid()) - rb.d) > dist_tol)
        continue;
      Moments both = ra.m;
      both.merge(rb.m);
      Eigen::Vector3d n, c;
      double d, mse;
      if (!fit_plane(both, n, d, c, mse) || mse > 0.25 * dist_tol * dist_tol) continue;
      const int fa = find(a), fb = find(b);
      if (fa != fb) parent[std::max(fa, fb)] = std::min(fa, fb);
    }
  }

  // 5. Final fits, size filters, labels, area and covering rectangles.
  std::vector<Moments> merged(static_cast<std::size_t>(R));
  for (int r = 0; r < R; ++r) merged[find(r)].merge(regions[r].m);
  std::vector<int> final_id(static_cast<std::size_t>(R), -1);
  std::vector<ScenePlane> planes;
  for (int r = 0; r < R; ++r) {
    if (find(r) != r || merged[r].n < params.min_region_pixels) continue;
    ScenePlane plane;
    double mse;
    if (!fit_plane(merged[r], plane.normal_C, plane.offset, plane.centroid_C, mse)) continue;
    plane.rms = std::sqrt(mse);
    final_id[r] = static_cast<int>(planes.size());
    planes.push_back(plane);
  }
  for (int r = 0; r < R; ++r) final_id[r] = final_id[find(r)];

  for (int i = 0; i < N; ++i)
    if (label[i] >= 0) label[i] = final_id[label[i]] >= 0 ? final_id[label[i]] : kFree;
  measure_planes(planes, label, K);

  std::vector<ScenePlane> kept;
  std::vector<int> kept_id(planes.size(), -1);
  for (std::size_t id = 0; id < planes.size(); ++id) {
    if (planes[id].area < params.min_plane_area || planes[id].pixel_count < params.min_region_pixels) continue;
    kept_id[id] = static_cast<int>(kept.size());
    kept.push_back(planes[id]);
  }
  for (int i = 0; i < N; ++i)
    if (label[i] >= 0) label[i] = kept_id[label[i]] >= 0 ? kept_id[label[i]] : kFree;
  return kept;
}

}  // namespace binpick::recognition::detail
