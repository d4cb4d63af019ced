// Surface samples of a model and their agreement with a depth image under a pose.
#include "verify.hpp"

#include "binpick/core/error.hpp"
#include "simd_level.hpp"
#include "verify_detail.hpp"
#include "verify_simd.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace binpick::recognition {

namespace {

TriangleMesh box_mesh(const OrientedBox& box) {
  TriangleMesh m;
  const Eigen::Vector3d h = box.half_extents;
  for (int c = 0; c < 8; ++c)
    m.vertices.push_back(box.X_AB *
                         Eigen::Vector3d((c & 1 ? 1 : -1) * h.x(), (c & 2 ? 1 : -1) * h.y(), (c & 4 ? 1 : -1) * h.z()));
  // Outward quads as two triangles each (vertex bit 0 = x, bit 1 = y, bit 2 = z).
  const int q[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

// std::lround for a value in (-0.5, 2^31) without the out-of-line libm call: the fraction left by
// truncation is exact, so the result is bit-for-bit lround's (halves away from zero).
int round_half_away(double x) {
  const int k = static_cast<int>(x);
  return k + (x - k >= 0.5 ? 1 : 0);
}

// std::fmod(x, 1.0) for x >= 0 (equally exact), inline: the dense reference samples run it millions
// of times per frame.
double fraction(double x) { return x - static_cast<double>(static_cast<long long>(x)); }

// A sample facing the camera inside the image: its pixel and predicted depth.
struct Projected {
  int u, v;
  double z;
};

}  // namespace

SurfaceSamples sample_surface(const ObjectModel& model, double spacing) {
  require_input(std::isfinite(spacing) && spacing > 0.0,
                "surface sample spacing: expected > 0 m, got " + std::to_string(spacing));
  const TriangleMesh mesh = model.mesh.empty() ? box_mesh(model.boundary_box) : model.mesh;
  SurfaceSamples s;
  s.spacing = spacing;
  const double per_area = 1.0 / (spacing * spacing);
  double total_area = 0.0;
  for (const auto& tri : mesh.triangles)
    total_area +=
        0.5 * (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]).norm();
  s.p_O.reserve(static_cast<std::size_t>(total_area * per_area) + 2);
  s.n_O.reserve(s.p_O.capacity());
  double carry = 0.0;  // error diffusion: small triangles still add up to their share
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area < 1e-14) continue;
    const Eigen::Vector3d n = cr.normalized();
    carry += area * per_area;
    const int k = static_cast<int>(std::floor(carry));
    carry -= k;
    // R2 low-discrepancy points in the unit square, folded into the triangle.
    constexpr double kA1 = 0.7548776662466927, kA2 = 0.5698402909980532;
    for (int i = 0; i < k; ++i) {
      double u = fraction(0.5 + kA1 * (i + 1)), v = fraction(0.5 + kA2 * (i + 1));
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      s.p_O.push_back(a + u * (b - a) + v * (c - a));
      s.n_O.push_back(n);
    }
  }
  // Like normals next to each other (the mesh's triangles come in no order): samples of one face,
  // or of a few facets of a curved one, then form the runs group_samples() bounds. The order of
  // the samples changes no count of depth_support(), only that of its inlier pixels.
  const auto cell = [](double x, double size) { return static_cast<std::int64_t>(std::floor(x / size)) + (1 << 15); };
  std::vector<std::pair<std::int64_t, std::uint32_t>> order(s.p_O.size());
  for (std::size_t i = 0; i < s.p_O.size(); ++i) {
    const Eigen::Vector3d& n = s.n_O[i];
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    const int face = 2 * axis + (n[axis] < 0.0 ? 1 : 0);
    const double a = n[(axis + 1) % 3] / std::abs(n[axis]), b = n[(axis + 2) % 3] / std::abs(n[axis]);
    const Eigen::Vector3d& p = s.p_O[i];
    constexpr double kNormalCell = 0.2, kPlaceCell = 0.03;
    std::int64_t key = face;
    key = (key << 4) | (cell(a, kNormalCell) & 15);
    key = (key << 4) | (cell(b, kNormalCell) & 15);
    for (int k = 0; k < 3; ++k) key = (key << 10) | (cell(p[k], kPlaceCell) & 1023);
    order[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::stable_sort(order.begin(), order.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  SurfaceSamples sorted;
  sorted.spacing = s.spacing;
  sorted.p_O.reserve(s.p_O.size());
  sorted.n_O.reserve(s.p_O.size());
  for (const auto& [key, i] : order) {
    sorted.p_O.push_back(s.p_O[i]);
    sorted.n_O.push_back(s.n_O[i]);
  }
  group_samples(sorted);
  return sorted;
}

void group_samples(SurfaceSamples& s) {
  s.groups.clear();
  const std::size_t count = s.p_O.size();
  constexpr std::size_t kMaxGroup = 64;
  constexpr double kMinCos = 0.969;   // about 0.25 rad
  constexpr double kMaxReach = 0.04;  // m
  // |d| <= kMaxReach exactly when |d|^2 <= this (the largest double whose rounded root is at most
  // kMaxReach; the rounded root is monotonic): the same groups without a root per sample.
  static const double kMaxReach2 = [] {
    double t = kMaxReach * kMaxReach;
    while (std::sqrt(t) > kMaxReach) t = std::nextafter(t, 0.0);
    while (std::sqrt(std::nextafter(t, 1.0)) <= kMaxReach) t = std::nextafter(t, 1.0);
    return t;
  }();
  s.groups.reserve(count / 16 + 1);
  for (std::size_t b = 0; b < count;) {
    std::size_t e = b + 1;
    while (e < count && e - b < kMaxGroup && s.n_O[e].dot(s.n_O[b]) >= kMinCos &&
           (s.p_O[e] - s.p_O[b]).squaredNorm() <= kMaxReach2)
      ++e;
    SampleGroup g;
    g.begin = static_cast<std::uint32_t>(b);
    g.end = static_cast<std::uint32_t>(e);
    Eigen::Vector3d lo = s.p_O[b], hi = s.p_O[b], n = Eigen::Vector3d::Zero();
    for (std::size_t i = b; i < e; ++i) {
      lo = lo.cwiseMin(s.p_O[i]);
      hi = hi.cwiseMax(s.p_O[i]);
      n += s.n_O[i];
    }
    g.centre_O = 0.5 * (lo + hi);
    g.centre_norm = g.centre_O.norm();
    g.normal_O = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(s.n_O[b].normalized());
    // The largest norm is the root of the largest squared norm, bit for bit (the rounded square
    // root is monotonic): one root per group instead of two per sample.
    double radius2 = 0.0, cone2 = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      radius2 = std::max(radius2, (s.p_O[i] - g.centre_O).squaredNorm());
      cone2 = std::max(cone2, (s.n_O[i] - g.normal_O).squaredNorm());
    }
    g.radius = std::sqrt(radius2);
    g.cone = std::sqrt(cone2);
    s.groups.push_back(g);
    b = e;
  }
  // Columns for the vector builds, padded to a whole vector (8 lanes) past the last sample.
  s.column_count = count;
  s.column_stride = (count + 15) / 8 * 8;
  s.columns.assign(6 * s.column_stride, 0.0);
  for (std::size_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) {
      s.columns[k * s.column_stride + i] = s.p_O[i][k];
      s.columns[(3 + k) * s.column_stride + i] = s.n_O[i][k];
    }
}

DepthSupport depth_support(const SurfaceSamples& samples, const Pose& X_CO, const DepthImage& depth, const CameraIntrinsics& K,
                           double inlier_tol, double through_margin, bool keep_pixels) {
  DepthSupport d;
  const Eigen::Matrix3d R = X_CO.linear();
  const Eigen::Vector3d t = X_CO.translation();
  // The hot loop of verification (millions of samples per frame), in two passes. The first
  // projects every sample without a data-dependent branch (about half face away: a branch on
  // that mispredicts constantly); the second reads the depths, whose loads no longer wait behind
  // mispredicted branches and so overlap. Samples are posed two at a time (pose_pair()). The
  // arithmetic and the rounding are those of the plain version, bit for bit (test_verify.cpp holds
  // it and compares count for count). Where the CPU offers AVX2 or AVX-512 (simd_level()) and the
  // samples carry their columns, a wider build of the same arithmetic runs instead
  // (verify_avx2.cpp, verify_avx512.cpp); this one stays the portable reference they are tested on.
  const std::size_t count = samples.p_O.size();
  Projected* out = nullptr;  // the portable path's scratch, below
  const double u_hi = depth.width - 0.5, v_hi = depth.height - 0.5;
  std::size_t kept = 0;
  // One sample posed and projected (uf = fx·x/z + cx, vf likewise), kept when it faces the camera
  // inside the image.
  const auto keep = [&](double uf, double vf, double z, double facing_dot) {
    const bool front = !(z <= 1e-3) & !(facing_dot >= 0.0);  // else behind, or facing away
    // lround(uf) lies in [0, width) exactly when uf does in (-0.5, width - 0.5); NaN fails too.
    const bool inside = front & (uf > -0.5) & (uf < u_hi) & (vf > -0.5) & (vf < v_hi);
    const int u = round_half_away(inside ? uf : 0.0), v = round_half_away(inside ? vf : 0.0);
    out[kept] = {u, v, z};
    kept += inside;
  };
  const auto project = [&](std::size_t begin, std::size_t end) {
    std::size_t i = begin;
    for (; i + 1 < end; i += 2) {
      const detail::PosedPair q = detail::pose_pair(R, t, samples.p_O[i], samples.p_O[i + 1], samples.n_O[i], samples.n_O[i + 1]);
      const Eigen::Array2d uf = K.fx * q.x / q.z + K.cx, vf = K.fy * q.y / q.z + K.cy;
      keep(uf[0], vf[0], q.z[0], q.facing_dot[0]);
      keep(uf[1], vf[1], q.z[1], q.facing_dot[1]);
    }
    if (i < end) {
      const Eigen::Vector3d p = R * samples.p_O[i] + t;
      keep(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy, p.z(), (R * samples.n_O[i]).dot(p));
    }
  };
  const float* image = depth.depth.data();
  int measured = 0, inliers = 0;
  // Reads the depths of the kept samples [from, kept).
  const auto evaluate = [&](std::size_t from) {
    for (std::size_t k = from; k < kept; ++k) {
      const int pixel = out[k].v * depth.width + out[k].u;
      const float z = image[pixel];
      const double dz = static_cast<double>(z) - out[k].z;
      const bool finite = std::isfinite(z);
      const bool inlier = std::abs(dz) <= inlier_tol;  // false for NaN
      measured += finite;
      inliers += inlier;
      if (inlier && keep_pixels) d.inlier_pixels.push_back(pixel);
      if (finite && !inlier && dz > through_margin &&
          detail::farther_around(depth, out[k].u, out[k].v, out[k].z + through_margin))
        ++d.through;
    }
  };
  // A sample faces away when (R n)·(R p + t) = n·(p - o) >= 0, o the camera's centre in the object
  // frame. Over a group, n·(p - o) >= n_c·(c - o) - radius - cone·(|c - o| + radius); where that is
  // clearly positive (a margin far above the rounding of the per-sample dot), every sample of the
  // group would fail the facing test: about half the samples of a pose are skipped so.
  // |c - o| <= |c| + |o| stands in for the distance (a larger one only skips less), so no square
  // root per group.
  const Eigen::Vector3d o = -(R.transpose() * t);
  const double o_norm = o.norm();
  const auto faces_away = [&](const SampleGroup& g) {
    const double wn = g.centre_norm + o_norm;
    return g.normal_O.dot(g.centre_O - o) - g.radius - g.cone * (wn + g.radius) > 1e-9 * (1.0 + wn);
  };
  const bool grouped = !samples.groups.empty() && samples.groups.back().end == count;  // else none, or stale
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  const detail::SimdLevel level = detail::simd_level();
  if (level != detail::SimdLevel::kSse2 && samples.column_count == count && count > 0) {
    // The runs of samples to test: runs of groups not facing away, merged (fewer partial vectors).
    // Built without a branch on the facing test (which goes either way unpredictably): a run's
    // begin is written where the previous group was skipped, its end where the next one is.
    static thread_local std::vector<std::uint32_t> ranges;
    std::size_t tested = 0, run_count = 0;
    if (!grouped) {
      ranges.assign({0u, static_cast<std::uint32_t>(count)});
      tested = count;
      run_count = 1;
    } else {
      const std::size_t n = samples.groups.size();
      if (ranges.size() < 2 * n + 2) ranges.resize(2 * n + 2);
      std::uint32_t* r = ranges.data();
      std::size_t begins = 0, ends = 0;
      bool previous = false, tests = !faces_away(samples.groups[0]);
      for (std::size_t k = 0; k < n; ++k) {
        const SampleGroup& g = samples.groups[k];
        const bool next = k + 1 < n && !faces_away(samples.groups[k + 1]);
        r[2 * begins] = g.begin;
        begins += tests & !previous;
        r[2 * ends + 1] = g.end;
        ends += tests & !next;
        tested += tests ? g.end - g.begin : 0;
        previous = tests;
        tests = next;
      }
      run_count = ends;
    }
    detail::SupportKernelArgs a;
    a.x = samples.columns.data();
    a.stride = samples.column_stride;
    a.ranges = ranges.data();
    a.range_count = run_count;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a.R[3 * r + c] = R(r, c);
      a.t[r] = t[r];
    }
    a.fx = K.fx;
    a.fy = K.fy;
    a.cx = K.cx;
    a.cy = K.cy;
    a.depth = &depth;
    a.inlier_tol = inlier_tol;
    a.through_margin = through_margin;
    static thread_local std::vector<std::int32_t> kept_pixels;
    static thread_local std::vector<double> kept_z;
    if (kept_pixels.size() < tested + 16) {
      kept_pixels.resize(tested + 16);
      kept_z.resize(tested + 16);
    }
    a.kept_pixels = kept_pixels.data();
    a.kept_z = kept_z.data();
    if (keep_pixels) {
      d.inlier_pixels.resize(tested + 16);
      a.pixels = d.inlier_pixels.data();
    }
    const detail::SupportCounts c =
        level == detail::SimdLevel::kAvx512 ? detail::depth_support_avx512(a) : detail::depth_support_avx2(a);
    d.facing = c.facing;
    d.measured = c.measured;
    d.inliers = c.inliers;
    d.through = c.through;
    if (keep_pixels) d.inlier_pixels.resize(static_cast<std::size_t>(c.inliers));
    return d;
  }
#endif
  static thread_local std::vector<Projected> scratch;
  if (scratch.size() < count) scratch.resize(count);
  out = scratch.data();
  if (!grouped) {
    project(0, count);
  } else {
    for (const SampleGroup& g : samples.groups)
      if (!faces_away(g)) project(g.begin, g.end);
  }
  evaluate(0);
  d.facing = static_cast<int>(kept);
  d.measured = measured;
  d.inliers = inliers;
  return d;
}

}  // namespace binpick::recognition
