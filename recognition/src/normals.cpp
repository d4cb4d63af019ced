// Per-pixel normals of an organized cloud. A plain central-difference cross product is too noisy
// for a light-section sensor (σ 0.5 mm over a 6 mm baseline ≈ 7°), so the two tangent vectors are
// box-averaged first (the "average 3-D gradient" idea): ~1° at σ = 0.5 mm with half_window 3.
#include "features_detail.hpp"
#include "normals_simd.hpp"
#include "simd_level.hpp"

#include "binpick/core/error.hpp"

#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#include <string>

namespace binpick::recognition {
namespace detail {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Whether the AVX2 kernels of normals_simd.hpp run (asked once per call, so a test's cap holds).
bool use_avx2() {
#if defined(BINPICK_NORMALS_AVX2)
  return simd_level() >= SimdLevel::kAvx2;
#else
  return false;
#endif
}

#if defined(__SSE2__)
// (x, y, z, 0) of a point, reading exactly its three floats.
inline __m128 load3(const Eigen::Vector3f& p) {
  const __m128 xy = _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p.data()));
  return _mm_movelh_ps(xy, _mm_load_ss(p.data() + 2));
}

// x where `mask` is set, NaN elsewhere.
inline __m128 or_nan(__m128 mask, __m128 x) { return _mm_or_ps(_mm_and_ps(mask, x), _mm_andnot_ps(mask, _mm_set1_ps(kNaN))); }

// Four pixels' x, y and z lanes transposed to (x, y, z) triples, each written as exactly its three
// floats into out[0..3].
inline void store_xyz4(__m128 x, __m128 y, __m128 z, Eigen::Vector3f* out) {
  __m128 w = _mm_setzero_ps();
  _MM_TRANSPOSE4_PS(x, y, z, w);
  const __m128 rows[4] = {x, y, z, w};
  for (int k = 0; k < 4; ++k) {
    float* d = out[k].data();
    _mm_storel_pi(reinterpret_cast<__m64*>(d), rows[k]);
    _mm_store_ss(d + 2, _mm_movehl_ps(rows[k], rows[k]));
  }
}
#endif

}  // namespace

void back_project(const DepthImage& depth, const CameraIntrinsics& K, Cloud& cloud) {
  cloud.width = depth.width;
  cloud.height = depth.height;
  const std::size_t n = depth.depth.size();
  cloud.points.resize(n);
  const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  [[maybe_unused]] const bool wide = use_avx2();
  for (int v = 0; v < depth.height; ++v) {
    const float yv = (static_cast<float>(v) - cy) * ify;
    int u0 = 0;
#if defined(BINPICK_NORMALS_AVX2)
    if (wide && depth.width > 0) {
      const std::size_t r = static_cast<std::size_t>(v) * depth.width;
      u0 = avx2::back_project_row(depth.depth.data() + r, depth.width, cx, ifx, yv, cloud.points[r].data());
    }
#endif
#if defined(__SSE2__)
    // Four pixels at a time: the same products as below, a hole (not finite or not positive)
    // masked to NaN, then transposed to (x, y, z) triples.
    {
      const float* zrow = depth.depth.data() + static_cast<std::size_t>(v) * depth.width;
      Eigen::Vector3f* prow = cloud.points.data() + static_cast<std::size_t>(v) * depth.width;
      const __m128 zero = _mm_setzero_ps(), vcx = _mm_set1_ps(cx), vifx = _mm_set1_ps(ifx);
      const __m128 vyv = _mm_set1_ps(yv), four = _mm_set1_ps(4.0f);
      __m128 uf =
          _mm_setr_ps(static_cast<float>(u0), static_cast<float>(u0 + 1), static_cast<float>(u0 + 2), static_cast<float>(u0 + 3));
      for (; u0 + 4 <= depth.width; u0 += 4, uf = _mm_add_ps(uf, four)) {
        const __m128 z = _mm_loadu_ps(zrow + u0);
        const __m128 ok = _mm_and_ps(_mm_cmpeq_ps(_mm_sub_ps(z, z), zero), _mm_cmpgt_ps(z, zero));
        store_xyz4(or_nan(ok, _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(uf, vcx), vifx), z)), or_nan(ok, _mm_mul_ps(vyv, z)),
                   or_nan(ok, z), prow + u0);
      }
    }
#endif
    for (int u = u0; u < depth.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * depth.width + u;
      const float z = depth.depth[i];
      if (std::isfinite(z) && z > 0.0f) {
        cloud.points[i] = Eigen::Vector3f((static_cast<float>(u) - cx) * ifx * z, yv * z, z);
      } else {
        cloud.points[i] = Eigen::Vector3f(kNaN, kNaN, kNaN);
      }
    }
  }
}

namespace {

// The tangents of pixel u of a row (its points; `up` and `down`: the rows h above and below, null
// past the border) into L's eight channels.
inline void pixel_tangents(const Eigen::Vector3f* row, const Eigen::Vector3f* up, const Eigen::Vector3f* down, int W, int h,
                           float ifx, float* L, int u) {
  constexpr int C = 8;
  // A tangent over `h` pixels each way, one-sided next to a jump or a hole so normals reach
  // up to an object's silhouette. A missing point has z = NaN, which fails every |Δz| < tol
  // test (tol is NaN too at a missing pixel), so no separate validity test is needed.
  const Eigen::Vector3f& p = row[u];
  const float z = p.z();
  const float tol = jump_tolerance(z, ifx, h);
  // Central difference to the neighbours `plus` and `minus` (null past the border), doubled
  // when only one side is usable; t = 3 tangent floats, valid = the count channel.
#if defined(__SSE2__)
  // One SIMD vector per tangent (x, y, z, 0): the same products and differences as the
  // scalar form below, lane by lane. The du store's 4th lane lands on dv's first channel and
  // the dv store's on the du count, both written afterwards.
  const __m128 P = load3(p);
  const auto tangent = [&](const Eigen::Vector3f* plus, const Eigen::Vector3f* minus, bool& any) {
    const bool okp = plus != nullptr && std::abs(plus->z() - z) < tol;
    const bool okm = minus != nullptr && std::abs(z - minus->z()) < tol;
    const __m128 a = okp ? load3(*plus) : P;
    const __m128 b = okm ? load3(*minus) : P;
    any = okp || okm;
    const __m128 sc = _mm_set1_ps(okp && okm ? 1.0f : 2.0f);
    return any ? _mm_mul_ps(sc, _mm_sub_ps(a, b)) : _mm_setzero_ps();
  };
  bool any_u = false, any_v = false;
  const __m128 tu = tangent(u + h < W ? row + u + h : nullptr, u - h >= 0 ? row + u - h : nullptr, any_u);
  const __m128 tv = tangent(down != nullptr ? down + u : nullptr, up != nullptr ? up + u : nullptr, any_v);
  _mm_storeu_ps(&L[u * C + 0], tu);
  _mm_storeu_ps(&L[u * C + 3], tv);
  L[u * C + 6] = any_u ? 1.0f : 0.0f;
  L[u * C + 7] = any_v ? 1.0f : 0.0f;
#else
  const auto tangent = [&](const Eigen::Vector3f* plus, const Eigen::Vector3f* minus, float* t, float& valid) {
    const bool okp = plus != nullptr && std::abs(plus->z() - z) < tol;
    const bool okm = minus != nullptr && std::abs(z - minus->z()) < tol;
    const Eigen::Vector3f& a = okp ? *plus : p;
    const Eigen::Vector3f& b = okm ? *minus : p;
    const bool any = okp || okm;
    const float sc = okp && okm ? 1.0f : 2.0f;
    t[0] = any ? sc * (a.x() - b.x()) : 0.0f;
    t[1] = any ? sc * (a.y() - b.y()) : 0.0f;
    t[2] = any ? sc * (a.z() - b.z()) : 0.0f;
    valid = any ? 1.0f : 0.0f;
  };
  tangent(u + h < W ? row + u + h : nullptr, u - h >= 0 ? row + u - h : nullptr, &L[u * C + 0], L[u * C + 6]);
  tangent(down != nullptr ? down + u : nullptr, up != nullptr ? up + u : nullptr, &L[u * C + 3], L[u * C + 7]);
#endif
}

// The normals of the organized cloud row by row: row_out(v) gives where row v's W normals go and
// row_done(v) is called once they are there, so a consumer (the 2×2 binning) can use each row
// while it is in cache instead of a full-image normal buffer.
template <class RowOut, class RowDone>
void normals_by_row(const Cloud& cloud, const CameraIntrinsics& K, int h, RowOut&& row_out, RowDone&& row_done) {
  const int W = cloud.width, H = cloud.height;
  if (W <= 0 || H <= 0) return;
  const float ifx = static_cast<float>(1.0 / K.fx);
  [[maybe_unused]] const bool wide = use_avx2();

  // Separable box filter over per-pixel tangents, streamed row by row: each image row's tangents
  // are summed horizontally into a ring of 2h+2 rows, and `acc` slides over the ring vertically,
  // so the working set stays in cache (no full-image temporaries). A pixel's eight channels (du xyz,
  // dv xyz, du count, dv count) are adjacent.
  constexpr int C = 8;
  const std::size_t Wc = static_cast<std::size_t>(W);
  // The AVX2 path filters two rows at a time (their sliding sums overlap), one more ring row.
  const int ring_rows = 2 * h + 2 + (wide ? 1 : 0);
  static thread_local std::vector<float> line, line2, ring, acc;  // reused between frames (see features.cpp)
  line.assign(C * Wc, 0.0f);
  if (wide) line2.assign(C * Wc, 0.0f);
  ring.resize(static_cast<std::size_t>(ring_rows) * C * Wc);
  acc.assign(C * Wc, 0.0f);
  const Eigen::Vector3f* points = cloud.points.data();
#if defined(__SSE2__)
  // The rows' x, y and z planes for the four-pixel path of horizontal_row(): rows v-h, v and v+h,
  // each split once, in a ring of 2h+1 rows.
  const int soa_rows = 2 * h + 1 + (wide ? 1 : 0);
  static thread_local std::vector<float> soa;
  soa.resize(static_cast<std::size_t>(soa_rows) * 3 * Wc);
  int soa_next = 0;  // the next row to split
  const auto soa_row = [&](int v, int k) {
    return soa.data() + (static_cast<std::size_t>(v % soa_rows) * 3 + static_cast<std::size_t>(k)) * Wc;
  };
  const auto soa_until = [&](int last) {
    for (; soa_next <= last; ++soa_next) {
      const Eigen::Vector3f* row = points + static_cast<std::size_t>(soa_next) * Wc;
      float* x = soa.data() + static_cast<std::size_t>(soa_next % soa_rows) * 3 * Wc;
      float* y = x + Wc;
      float* z = y + Wc;
#if defined(BINPICK_NORMALS_AVX2)
      if (wide) {
        avx2::split_xyz(row->data(), Wc, x, y, z);
        continue;
      }
#endif
      for (std::size_t u = 0; u < Wc; ++u) {
        x[u] = row[u].x();
        y[u] = row[u].y();
        z[u] = row[u].z();
      }
    }
  };
#endif
  const auto horizontal_row = [&](int v) {
#if defined(__SSE2__)
    soa_until(std::min(v + h, H - 1));
#endif
    float* L = line.data();
    const Eigen::Vector3f* row = points + static_cast<std::size_t>(v) * Wc;
    const Eigen::Vector3f* up = v - h >= 0 ? row - static_cast<std::size_t>(h) * Wc : nullptr;
    const Eigen::Vector3f* down = v + h < H ? row + static_cast<std::size_t>(h) * Wc : nullptr;
    const auto pixel = [&](int u) { pixel_tangents(row, up, down, W, h, ifx, L, u); };
#if defined(__SSE2__)
    // Inside the image (all four neighbours exist), four pixels at a time on the rows' x, y, z
    // planes: the same comparisons, selections, differences and products as pixel(), lane by
    // lane, then transposed to the eight interleaved channels.
    const bool inner_row = up != nullptr && down != nullptr;
    const int lo = inner_row ? std::min(h, W) : W;
    const int hi = inner_row ? std::max(lo, W - h) : W;
    float* out = ring.data() + static_cast<std::size_t>(v % ring_rows) * C * Wc;
#if defined(BINPICK_NORMALS_AVX2)
    avx2::BoxChain chain;
#endif
    int u = 0;
    for (; u < lo; ++u) pixel(u);
    if (hi - lo >= 4) {
      const float* xc = soa_row(v, 0);
      const float* yc = soa_row(v, 1);
      const float* zc = soa_row(v, 2);
      const float* xd = soa_row(v + h, 0);
      const float* yd = soa_row(v + h, 1);
      const float* zd = soa_row(v + h, 2);
      const float* xu = soa_row(v - h, 0);
      const float* yu = soa_row(v - h, 1);
      const float* zu = soa_row(v - h, 2);
#if defined(BINPICK_NORMALS_AVX2)
      if (wide) u = avx2::tangents_boxed({xc, yc, zc, xd, yd, zd, xu, yu, zu, h, ifx}, u, hi, W, L, out, chain);
#endif
      const __m128 sign = _mm_set1_ps(-0.0f), one = _mm_set1_ps(1.0f), two = _mm_set1_ps(2.0f);
      const __m128 steps = _mm_set1_ps(static_cast<float>(h)), vifx = _mm_set1_ps(ifx);
      const __m128 four = _mm_set1_ps(4.0f), slack = _mm_set1_ps(0.003f);
      const auto select = [](__m128 m, __m128 x, __m128 y) { return _mm_or_ps(_mm_and_ps(m, x), _mm_andnot_ps(m, y)); };
      for (; u + 4 <= hi; u += 4) {
        const __m128 Xc = _mm_loadu_ps(xc + u), Yc = _mm_loadu_ps(yc + u), Zc = _mm_loadu_ps(zc + u);
        // jump_tolerance(z, ifx, h), in its order of operations.
        const __m128 tol = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_mul_ps(steps, Zc), vifx), four), slack);
        const auto tangent = [&](__m128 Xp, __m128 Yp, __m128 Zp, __m128 Xm, __m128 Ym, __m128 Zm, __m128* t, __m128& valid) {
          const __m128 okp = _mm_cmplt_ps(_mm_andnot_ps(sign, _mm_sub_ps(Zp, Zc)), tol);
          const __m128 okm = _mm_cmplt_ps(_mm_andnot_ps(sign, _mm_sub_ps(Zc, Zm)), tol);
          const __m128 any = _mm_or_ps(okp, okm);
          const __m128 sc = select(_mm_and_ps(okp, okm), one, two);
          t[0] = _mm_and_ps(any, _mm_mul_ps(sc, _mm_sub_ps(select(okp, Xp, Xc), select(okm, Xm, Xc))));
          t[1] = _mm_and_ps(any, _mm_mul_ps(sc, _mm_sub_ps(select(okp, Yp, Yc), select(okm, Ym, Yc))));
          t[2] = _mm_and_ps(any, _mm_mul_ps(sc, _mm_sub_ps(select(okp, Zp, Zc), select(okm, Zm, Zc))));
          valid = _mm_and_ps(any, one);
        };
        __m128 ch[8];
        tangent(_mm_loadu_ps(xc + u + h), _mm_loadu_ps(yc + u + h), _mm_loadu_ps(zc + u + h), _mm_loadu_ps(xc + u - h),
                _mm_loadu_ps(yc + u - h), _mm_loadu_ps(zc + u - h), ch, ch[6]);
        tangent(_mm_loadu_ps(xd + u), _mm_loadu_ps(yd + u), _mm_loadu_ps(zd + u), _mm_loadu_ps(xu + u), _mm_loadu_ps(yu + u),
                _mm_loadu_ps(zu + u), ch + 3, ch[7]);
        __m128 a0 = ch[0], a1 = ch[1], a2 = ch[2], a3 = ch[3];
        __m128 b0 = ch[4], b1 = ch[5], b2 = ch[6], b3 = ch[7];
        _MM_TRANSPOSE4_PS(a0, a1, a2, a3);
        _MM_TRANSPOSE4_PS(b0, b1, b2, b3);
        float* o = &L[static_cast<std::size_t>(u) * C];
        _mm_storeu_ps(o + 0, a0);
        _mm_storeu_ps(o + 4, b0);
        _mm_storeu_ps(o + 8, a1);
        _mm_storeu_ps(o + 12, b1);
        _mm_storeu_ps(o + 16, a2);
        _mm_storeu_ps(o + 20, b2);
        _mm_storeu_ps(o + 24, a3);
        _mm_storeu_ps(o + 28, b3);
      }
    }
    for (; u < W; ++u) pixel(u);
#else
    float* out = ring.data() + static_cast<std::size_t>(v % ring_rows) * C * Wc;
    for (int u = 0; u < W; ++u) pixel(u);
#endif
#if defined(BINPICK_NORMALS_AVX2)
    if (wide) {
      avx2::box_finish(L, W, h, out, chain);
      return;
    }
#endif
    // The eight channels of a pixel are adjacent, so they slide together as two SIMD vectors.
    float s[C] = {};
    for (int u = 0; u <= std::min(h, W - 1); ++u)
      for (int k = 0; k < C; ++k) s[k] += L[u * C + k];
    for (int u = 0; u < W; ++u) {
      for (int k = 0; k < C; ++k) out[u * C + k] = s[k];
      if (u + h + 1 < W)
        for (int k = 0; k < C; ++k) s[k] += L[(u + h + 1) * C + k];
      if (u - h >= 0)
        for (int k = 0; k < C; ++k) s[k] -= L[(u - h) * C + k];
    }
  };
  const auto ring_row = [&](int v) { return ring.data() + static_cast<std::size_t>(v % ring_rows) * C * Wc; };
#if defined(BINPICK_NORMALS_AVX2)
  // Rows v and v + 1, both inside the image by h rows: horizontal_row() for each, with their two
  // chains of dependent additions (the sliding sums) interleaved so they overlap.
  const auto pair_inner = [&](int v) { return v - h >= 0 && v + 1 + h < H && W - h - std::min(h, W) >= 8; };
  const auto horizontal_pair = [&](int v) {
    soa_until(v + 1 + h);
    const auto tangent_rows = [&](int r) {
      return avx2::TangentRows{soa_row(r, 0),
                               soa_row(r, 1),
                               soa_row(r, 2),
                               soa_row(r + h, 0),
                               soa_row(r + h, 1),
                               soa_row(r + h, 2),
                               soa_row(r - h, 0),
                               soa_row(r - h, 1),
                               soa_row(r - h, 2),
                               h,
                               ifx};
    };
    const Eigen::Vector3f* row_a = points + static_cast<std::size_t>(v) * Wc;
    const Eigen::Vector3f* row_b = row_a + Wc;
    const std::size_t hw = static_cast<std::size_t>(h) * Wc;
    float* La = line.data();
    float* Lb = line2.data();
    const int lo = std::min(h, W), hi = std::max(lo, W - h);
    int u = 0;
    for (; u < lo; ++u) {
      pixel_tangents(row_a, row_a - hw, row_a + hw, W, h, ifx, La, u);
      pixel_tangents(row_b, row_b - hw, row_b + hw, W, h, ifx, Lb, u);
    }
    avx2::BoxChain ca, cb;
    u = avx2::tangents_boxed2(tangent_rows(v), tangent_rows(v + 1), u, hi, W, La, Lb, ring_row(v), ring_row(v + 1), ca, cb);
    for (; u < W; ++u) {
      pixel_tangents(row_a, row_a - hw, row_a + hw, W, h, ifx, La, u);
      pixel_tangents(row_b, row_b - hw, row_b + hw, W, h, ifx, Lb, u);
    }
    avx2::box_finish2(La, Lb, W, h, ring_row(v), ring_row(v + 1), ca, cb);
  };
  int produced = h;  // the last row filtered
  // Filters row `add` (and the next, when a pair fits) unless that is done.
  const auto produce = [&](int add) {
    if (add >= H || add <= produced) return;
    if (pair_inner(add)) {
      horizontal_pair(add);
      produced = add + 1;
    } else {
      horizontal_row(add);
      produced = add;
    }
  };
#endif
  for (int v = 0; v <= std::min(h, H - 1); ++v) {
    horizontal_row(v);
    const float* row = ring_row(v);
    float* a = acc.data();
#if defined(BINPICK_NORMALS_AVX2)
    if (wide) {
      avx2::add(a, row, C * Wc);
      continue;
    }
#endif
    for (std::size_t k = 0; k < C * Wc; ++k) a[k] += row[k];
  }
  const float min_count = static_cast<float>((h + 1) * (h + 1));  // a quarter window or more
  const float* a = acc.data();
  for (int v = 0; v < H; ++v) {
    const Eigen::Vector3f* prow = points + static_cast<std::size_t>(v) * Wc;
    Eigen::Vector3f* nrow = row_out(v);
    int u0 = 0;
#if defined(BINPICK_NORMALS_AVX2)
    // The AVX2 path filters the entering row first (its ring slot is outside this row's window),
    // so the window slides in the same pass that reads it for the normals.
    int slid = 0;  // pixels whose sums are slid already
    if (wide) {
      produce(v + h + 1);
      u0 = slid = avx2::normals_row(acc.data(), v - h >= 0 ? ring_row(v - h) : nullptr,
                                    v + h + 1 < H ? ring_row(v + h + 1) : nullptr, prow->data(), W, min_count, nrow->data());
    }
#endif
#if defined(__SSE2__)
    // Four pixels at a time, in Eigen's order of operations for cross(), norm() (x² + (y² + z²)),
    // the division and dot(), so the normals are the same as the scalar loop's below.
    {
      const __m128 zero = _mm_setzero_ps(), sign = _mm_set1_ps(-0.0f);
      const __m128 minc = _mm_set1_ps(min_count), tiny = _mm_set1_ps(1e-12f);
      for (; u0 + 4 <= W; u0 += 4) {
        const float* q = a + static_cast<std::size_t>(u0) * C;
        __m128 ax = _mm_loadu_ps(q), ay = _mm_loadu_ps(q + 8), az = _mm_loadu_ps(q + 16), bx = _mm_loadu_ps(q + 24);
        __m128 by = _mm_loadu_ps(q + 4), bz = _mm_loadu_ps(q + 12), cu = _mm_loadu_ps(q + 20), cv = _mm_loadu_ps(q + 28);
        _MM_TRANSPOSE4_PS(ax, ay, az, bx);  // du x, y, z and dv x of the four pixels
        _MM_TRANSPOSE4_PS(by, bz, cu, cv);  // dv y, z and the two counts
        const __m128 nx = _mm_sub_ps(_mm_mul_ps(ay, bz), _mm_mul_ps(az, by));
        const __m128 ny = _mm_sub_ps(_mm_mul_ps(az, bx), _mm_mul_ps(ax, bz));
        const __m128 nz = _mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx));
        const __m128 len = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(nx, nx), _mm_add_ps(_mm_mul_ps(ny, ny), _mm_mul_ps(nz, nz))));
        const Eigen::Vector3f* p = prow + u0;
        const __m128 px = _mm_setr_ps(p[0].x(), p[1].x(), p[2].x(), p[3].x());
        const __m128 py = _mm_setr_ps(p[0].y(), p[1].y(), p[2].y(), p[3].y());
        const __m128 pz = _mm_setr_ps(p[0].z(), p[1].z(), p[2].z(), p[3].z());
        const __m128 finite = _mm_cmpeq_ps(_mm_sub_ps(pz, pz), zero);  // NaN and ±inf give NaN
        const __m128 valid =
            _mm_and_ps(_mm_and_ps(finite, _mm_cmpgt_ps(len, tiny)), _mm_and_ps(_mm_cmpnlt_ps(cu, minc), _mm_cmpnlt_ps(cv, minc)));
        __m128 ux = _mm_div_ps(nx, len), uy = _mm_div_ps(ny, len), uz = _mm_div_ps(nz, len);
        const __m128 dot = _mm_add_ps(_mm_mul_ps(ux, px), _mm_add_ps(_mm_mul_ps(uy, py), _mm_mul_ps(uz, pz)));
        const __m128 flip = _mm_and_ps(_mm_cmpgt_ps(dot, zero), sign);
        ux = _mm_xor_ps(ux, flip);
        uy = _mm_xor_ps(uy, flip);
        uz = _mm_xor_ps(uz, flip);
        store_xyz4(or_nan(valid, ux), or_nan(valid, uy), or_nan(valid, uz), nrow + u0);
      }
    }
#endif
    for (int u = u0; u < W; ++u) {
      nrow[u] = Eigen::Vector3f(kNaN, kNaN, kNaN);
      if (!std::isfinite(prow[u].z()) || a[u * C + 6] < min_count || a[u * C + 7] < min_count) continue;
      const Eigen::Vector3f du(a[u * C + 0], a[u * C + 1], a[u * C + 2]);
      const Eigen::Vector3f dv(a[u * C + 3], a[u * C + 4], a[u * C + 5]);
      Eigen::Vector3f nrm = du.cross(dv);
      const float len = nrm.norm();
      if (!(len > 1e-12f)) continue;
      nrm /= len;
      if (nrm.dot(prow[u]) > 0.0f) nrm = -nrm;
      nrow[u] = nrm;
    }
    row_done(v);
    // The row leaving the window and the one entering it in one pass over `acc`: (a - s) + e is
    // what the separate subtract and add passes gave. Their ring slots differ (2h+1 rows apart in
    // a ring of 2h+2), so `add` is filtered first.
    const int add = v + h + 1, sub = v - h;
    float* am = acc.data();
#if defined(BINPICK_NORMALS_AVX2)
    if (wide) {
      const std::size_t o = static_cast<std::size_t>(slid) * C, n = C * Wc - o;
      if (add < H && sub >= 0)
        avx2::slide(am + o, ring_row(sub) + o, ring_row(add) + o, n);
      else if (add < H)
        avx2::add(am + o, ring_row(add) + o, n);
      else if (sub >= 0)
        avx2::sub(am + o, ring_row(sub) + o, n);
      continue;
    }
#endif
    if (add < H) horizontal_row(add);
    if (add < H && sub >= 0) {
      const float* s = ring_row(sub);
      const float* e = ring_row(add);
      for (std::size_t k = 0; k < C * Wc; ++k) am[k] = (am[k] - s[k]) + e[k];
    } else if (add < H) {
      const float* e = ring_row(add);
      for (std::size_t k = 0; k < C * Wc; ++k) am[k] += e[k];
    } else if (sub >= 0) {
      const float* s = ring_row(sub);
      for (std::size_t k = 0; k < C * Wc; ++k) am[k] -= s[k];
    }
  }
}

}  // namespace

void compute_normals(Cloud& cloud, const CameraIntrinsics& K, int h) {
  const std::size_t W = static_cast<std::size_t>(cloud.width);
  cloud.normals.resize(W * static_cast<std::size_t>(cloud.height));
  Eigen::Vector3f* normals = cloud.normals.data();
  normals_by_row(
      cloud, K, h, [&](int v) { return normals + static_cast<std::size_t>(v) * W; }, [](int) {});
}

void compute_binned_normals(const Cloud& full, const CameraIntrinsics& K, int h, Cloud& out) {
  const int W = full.width / 2, H = full.height / 2;
  out.width = W;
  out.height = H;
  out.points.resize(static_cast<std::size_t>(W) * H);
  out.normals.resize(static_cast<std::size_t>(W) * H);
  const float ifx = static_cast<float>(1.0 / K.fx);
  const std::size_t FW = static_cast<std::size_t>(full.width);
  // Two full-resolution rows of normals: a cell row is binned as soon as its lower row is done.
  static thread_local std::vector<Eigen::Vector3f> pair_rows;
  pair_rows.resize(2 * FW);
  [[maybe_unused]] const bool wide = use_avx2();
  const auto bin_row = [&](int v) {
    const Eigen::Vector3f* r0 = full.points.data() + static_cast<std::size_t>(2 * v) * FW;
    const Eigen::Vector3f* r1 = r0 + FW;
    const Eigen::Vector3f* n0 = pair_rows.data();
    const Eigen::Vector3f* n1 = n0 + FW;
    int u = 0;
#if defined(BINPICK_NORMALS_AVX2)
    if (wide) {
      const std::size_t c0 = static_cast<std::size_t>(v) * W;
      u = avx2::bin_row(r0->data(), r1->data(), n0->data(), n1->data(), W, ifx, out.points[c0].data(), out.normals[c0].data());
    }
#endif
    for (; u < W; ++u) {
      const Eigen::Vector3f* q[4] = {r0 + 2 * u, r0 + 2 * u + 1, r1 + 2 * u, r1 + 2 * u + 1};
      const Eigen::Vector3f* qn[4] = {n0 + 2 * u, n0 + 2 * u + 1, n1 + 2 * u, n1 + 2 * u + 1};
      float zmin = std::numeric_limits<float>::infinity();
      for (const Eigen::Vector3f* p : q)
        if (p->z() < zmin) zmin = p->z();  // NaN compares false: holes never win
      Eigen::Vector3f sum = Eigen::Vector3f::Zero(), nsum = Eigen::Vector3f::Zero();
      int n = 0, nn = 0;
      if (std::isfinite(zmin)) {
        const float tol = jump_tolerance(zmin, ifx, 1);
        for (int k = 0; k < 4; ++k)
          if (q[k]->z() - zmin < tol) {
            sum += *q[k];
            ++n;
            const Eigen::Vector3f& nrm = *qn[k];
            if (std::isfinite(nrm.z())) {
              nsum += nrm;
              ++nn;
            }
          }
      }
      const std::size_t c = static_cast<std::size_t>(v) * W + u;
      out.points[c] = n > 0 ? Eigen::Vector3f(sum / static_cast<float>(n)) : Eigen::Vector3f(kNaN, kNaN, kNaN);
      // A cell's normal: the mean of its pixels' normals, kept only when they agree (not across a crease).
      const float len = nsum.norm();
      out.normals[c] =
          nn > 0 && len > 0.9f * static_cast<float>(nn) ? Eigen::Vector3f(nsum / len) : Eigen::Vector3f(kNaN, kNaN, kNaN);
    }
  };
  normals_by_row(
      full, K, h, [&](int v) { return pair_rows.data() + static_cast<std::size_t>(v & 1) * FW; },
      [&](int v) {
        if ((v & 1) != 0 && v / 2 < H) bin_row(v / 2);
      });
}

}  // namespace detail

std::vector<Eigen::Vector3f> estimate_normals(const DepthImage& depth, const CameraIntrinsics& intrinsics, int half_window) {
  detail::validate_depth_for_features(depth, intrinsics);
  require_input(half_window >= 1 && half_window <= 64,
                "estimate_normals: half_window must be in 1..64, got " + std::to_string(half_window));
  detail::Cloud cloud;
  detail::back_project(depth, intrinsics, cloud);
  detail::compute_normals(cloud, intrinsics, half_window);
  return std::vector<Eigen::Vector3f>(cloud.normals.begin(), cloud.normals.end());
}

}  // namespace binpick::recognition
