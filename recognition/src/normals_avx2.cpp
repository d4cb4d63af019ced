// The AVX2 kernels of normals_simd.hpp. Every function carries target("avx2") itself (no FMA: a
// fused multiply-add rounds once where the SSE2 path rounds twice) and touches only raw floats, so
// no inline function of a header is ever compiled for AVX2 and shared with the portable code.
#include "normals_simd.hpp"

#if defined(BINPICK_NORMALS_AVX2)

#include <immintrin.h>

#include <limits>

#define BINPICK_AVX2 __attribute__((target("avx2")))

namespace binpick::recognition::detail::avx2 {

namespace {

BINPICK_AVX2 inline __m256 select(__m256 m, __m256 x, __m256 y) { return _mm256_blendv_ps(y, x, m); }

// Eight rows of eight floats transposed in place.
BINPICK_AVX2 inline void transpose8(__m256* r) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 s0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
  r[0] = _mm256_permute2f128_ps(s0, s4, 0x20);
  r[1] = _mm256_permute2f128_ps(s1, s5, 0x20);
  r[2] = _mm256_permute2f128_ps(s2, s6, 0x20);
  r[3] = _mm256_permute2f128_ps(s3, s7, 0x20);
  r[4] = _mm256_permute2f128_ps(s0, s4, 0x31);
  r[5] = _mm256_permute2f128_ps(s1, s5, 0x31);
  r[6] = _mm256_permute2f128_ps(s2, s6, 0x31);
  r[7] = _mm256_permute2f128_ps(s3, s7, 0x31);
}

// Eight (x, y, z) triples (24 floats) split into their x, y and z lanes: blend the three loads so
// lane l holds the wanted coordinate of some point, then permute the points into order.
BINPICK_AVX2 inline void load_xyz8(const float* p, __m256& x, __m256& y, __m256& z) {
  const __m256 m0 = _mm256_loadu_ps(p), m1 = _mm256_loadu_ps(p + 8), m2 = _mm256_loadu_ps(p + 16);
  const __m256 tx = _mm256_blend_ps(_mm256_blend_ps(m0, m1, 0x92), m2, 0x24);
  const __m256 ty = _mm256_blend_ps(_mm256_blend_ps(m0, m1, 0x24), m2, 0x49);
  const __m256 tz = _mm256_blend_ps(_mm256_blend_ps(m0, m1, 0x49), m2, 0x92);
  x = _mm256_permutevar8x32_ps(tx, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
  y = _mm256_permutevar8x32_ps(ty, _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6));
  z = _mm256_permutevar8x32_ps(tz, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
}

// The inverse of load_xyz8().
BINPICK_AVX2 inline void store_xyz8(__m256 x, __m256 y, __m256 z, float* p) {
  const __m256 tx = _mm256_permutevar8x32_ps(x, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
  const __m256 ty = _mm256_permutevar8x32_ps(y, _mm256_setr_epi32(5, 0, 3, 6, 1, 4, 7, 2));
  const __m256 tz = _mm256_permutevar8x32_ps(z, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
  _mm256_storeu_ps(p, _mm256_blend_ps(_mm256_blend_ps(tx, ty, 0x92), tz, 0x24));
  _mm256_storeu_ps(p + 8, _mm256_blend_ps(_mm256_blend_ps(ty, tx, 0x92), tz, 0x49));
  _mm256_storeu_ps(p + 16, _mm256_blend_ps(_mm256_blend_ps(tx, ty, 0x49), tz, 0x92));
}

// Points 0, 2, .., 14 and 1, 3, .., 15 of sixteen (x, y, z) triples, coordinate by coordinate.
BINPICK_AVX2 inline void load_pairs8(const float* p, __m256* even, __m256* odd) {
  __m256 a[3], b[3];
  load_xyz8(p, a[0], a[1], a[2]);
  load_xyz8(p + 24, b[0], b[1], b[2]);
  for (int k = 0; k < 3; ++k) {
    even[k] =
        _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a[k], b[k], _MM_SHUFFLE(2, 0, 2, 0))), 0xD8));
    odd[k] =
        _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a[k], b[k], _MM_SHUFFLE(3, 1, 3, 1))), 0xD8));
  }
}

BINPICK_AVX2 inline __m256 or_nan(__m256 mask, __m256 x) {
  return _mm256_blendv_ps(_mm256_set1_ps(std::numeric_limits<float>::quiet_NaN()), x, mask);
}

// One tangent of eight pixels (x, y, z of the centres; plus and minus neighbours), as the SSE2 loop
// of normals.cpp: central difference, one-sided (doubled) next to a jump, zero without a neighbour.
BINPICK_AVX2 inline void tangent(const float* xp, const float* yp, const float* zp, const float* xm, const float* ym,
                                 const float* zm, __m256 Xc, __m256 Yc, __m256 Zc, __m256 tol, __m256* t, __m256& valid) {
  const __m256 sign = _mm256_set1_ps(-0.0f), one = _mm256_set1_ps(1.0f), two = _mm256_set1_ps(2.0f);
  const __m256 Xp = _mm256_loadu_ps(xp), Yp = _mm256_loadu_ps(yp), Zp = _mm256_loadu_ps(zp);
  const __m256 Xm = _mm256_loadu_ps(xm), Ym = _mm256_loadu_ps(ym), Zm = _mm256_loadu_ps(zm);
  const __m256 okp = _mm256_cmp_ps(_mm256_andnot_ps(sign, _mm256_sub_ps(Zp, Zc)), tol, _CMP_LT_OS);
  const __m256 okm = _mm256_cmp_ps(_mm256_andnot_ps(sign, _mm256_sub_ps(Zc, Zm)), tol, _CMP_LT_OS);
  const __m256 any = _mm256_or_ps(okp, okm);
  const __m256 sc = select(_mm256_and_ps(okp, okm), one, two);
  t[0] = _mm256_and_ps(any, _mm256_mul_ps(sc, _mm256_sub_ps(select(okp, Xp, Xc), select(okm, Xm, Xc))));
  t[1] = _mm256_and_ps(any, _mm256_mul_ps(sc, _mm256_sub_ps(select(okp, Yp, Yc), select(okm, Ym, Yc))));
  t[2] = _mm256_and_ps(any, _mm256_mul_ps(sc, _mm256_sub_ps(select(okp, Zp, Zc), select(okm, Zm, Zc))));
  valid = _mm256_and_ps(any, one);
}

}  // namespace

BINPICK_AVX2 int back_project_row(const float* zrow, int W, float cx, float ifx, float yv, float* points_xyz) {
  const __m256 zero = _mm256_setzero_ps(), vcx = _mm256_set1_ps(cx), vifx = _mm256_set1_ps(ifx);
  const __m256 vyv = _mm256_set1_ps(yv), eight = _mm256_set1_ps(8.0f);
  __m256 uf = _mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f);
  int u = 0;
  for (; u + 8 <= W; u += 8, uf = _mm256_add_ps(uf, eight)) {
    const __m256 z = _mm256_loadu_ps(zrow + u);
    const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(_mm256_sub_ps(z, z), zero, _CMP_EQ_OQ), _mm256_cmp_ps(z, zero, _CMP_GT_OS));
    store_xyz8(or_nan(ok, _mm256_mul_ps(_mm256_mul_ps(_mm256_sub_ps(uf, vcx), vifx), z)), or_nan(ok, _mm256_mul_ps(vyv, z)),
               or_nan(ok, z), points_xyz + 3 * static_cast<std::size_t>(u));
  }
  return u;
}

BINPICK_AVX2 void split_xyz(const float* xyz, std::size_t n, float* x, float* y, float* z) {
  std::size_t u = 0;
  for (; u + 8 <= n; u += 8) {
    __m256 vx, vy, vz;
    load_xyz8(xyz + 3 * u, vx, vy, vz);
    _mm256_storeu_ps(x + u, vx);
    _mm256_storeu_ps(y + u, vy);
    _mm256_storeu_ps(z + u, vz);
  }
  for (; u < n; ++u) {
    x[u] = xyz[3 * u];
    y[u] = xyz[3 * u + 1];
    z[u] = xyz[3 * u + 2];
  }
}

BINPICK_AVX2 int tangents(const TangentRows& r, int u, int hi, float* L) {
  const int h = r.h;
  const __m256 steps = _mm256_set1_ps(static_cast<float>(h)), vifx = _mm256_set1_ps(r.ifx);
  const __m256 four = _mm256_set1_ps(4.0f), slack = _mm256_set1_ps(0.003f);
  for (; u + 8 <= hi; u += 8) {
    const __m256 Xc = _mm256_loadu_ps(r.xc + u), Yc = _mm256_loadu_ps(r.yc + u), Zc = _mm256_loadu_ps(r.zc + u);
    // jump_tolerance(z, ifx, h), in its order of operations.
    const __m256 tol = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(steps, Zc), vifx), four), slack);
    __m256 ch[8];
    tangent(r.xc + u + h, r.yc + u + h, r.zc + u + h, r.xc + u - h, r.yc + u - h, r.zc + u - h, Xc, Yc, Zc, tol, ch, ch[6]);
    tangent(r.xd + u, r.yd + u, r.zd + u, r.xu + u, r.yu + u, r.zu + u, Xc, Yc, Zc, tol, ch + 3, ch[7]);
    transpose8(ch);
    float* o = L + static_cast<std::size_t>(u) * 8;
    for (int k = 0; k < 8; ++k) _mm256_storeu_ps(o + 8 * k, ch[k]);
  }
  return u;
}

namespace {

// Advances `chain` (running sum s) while the tangents it needs are in L[0..ready).
BINPICK_AVX2 inline void box_advance(const float* L, int W, int h, float* out, BoxChain& chain, __m256& s, int ready) {
  if (!chain.started) {
    const int first = h < W - 1 ? h : W - 1;
    if (ready <= first) return;
    s = _mm256_setzero_ps();
    for (int u = 0; u <= first; ++u) s = _mm256_add_ps(s, _mm256_loadu_ps(L + 8 * u));
    chain.started = true;
  }
  int u = chain.u;
  for (; u < W; ++u) {
    const int e = u + h + 1;
    if (e < W && e >= ready) break;
    _mm256_storeu_ps(out + 8 * u, s);
    if (e < W) s = _mm256_add_ps(s, _mm256_loadu_ps(L + 8 * e));
    if (u - h >= 0) s = _mm256_sub_ps(s, _mm256_loadu_ps(L + 8 * (u - h)));
  }
  chain.u = u;
}

}  // namespace

BINPICK_AVX2 int tangents_boxed(const TangentRows& r, int u, int hi, int W, float* L, float* out, BoxChain& chain) {
  __m256 s = _mm256_loadu_ps(chain.s);
  box_advance(L, W, r.h, out, chain, s, u);
  while (u + 8 <= hi) {
    u = tangents(r, u, u + 8, L);
    box_advance(L, W, r.h, out, chain, s, u);
  }
  _mm256_storeu_ps(chain.s, s);
  return u;
}

BINPICK_AVX2 void box_finish(const float* L, int W, int h, float* out, BoxChain& chain) {
  __m256 s = _mm256_loadu_ps(chain.s);
  box_advance(L, W, h, out, chain, s, W);
  _mm256_storeu_ps(chain.s, s);
}

namespace {

// box_advance() of two rows' chains, which advance in step (same width, same readiness).
BINPICK_AVX2 inline void box_advance2(const float* La, const float* Lb, int W, int h, float* outa, float* outb, BoxChain& ca,
                                      BoxChain& cb, __m256& sa, __m256& sb, int ready) {
  if (!ca.started) {
    const int first = h < W - 1 ? h : W - 1;
    if (ready <= first) return;
    sa = _mm256_setzero_ps();
    sb = _mm256_setzero_ps();
    for (int u = 0; u <= first; ++u) {
      sa = _mm256_add_ps(sa, _mm256_loadu_ps(La + 8 * u));
      sb = _mm256_add_ps(sb, _mm256_loadu_ps(Lb + 8 * u));
    }
    ca.started = cb.started = true;
  }
  int u = ca.u;
  for (; u < W; ++u) {
    const int e = u + h + 1;
    if (e < W && e >= ready) break;
    _mm256_storeu_ps(outa + 8 * u, sa);
    _mm256_storeu_ps(outb + 8 * u, sb);
    if (e < W) {
      sa = _mm256_add_ps(sa, _mm256_loadu_ps(La + 8 * e));
      sb = _mm256_add_ps(sb, _mm256_loadu_ps(Lb + 8 * e));
    }
    if (u - h >= 0) {
      sa = _mm256_sub_ps(sa, _mm256_loadu_ps(La + 8 * (u - h)));
      sb = _mm256_sub_ps(sb, _mm256_loadu_ps(Lb + 8 * (u - h)));
    }
  }
  ca.u = cb.u = u;
}

}  // namespace

BINPICK_AVX2 int tangents_boxed2(const TangentRows& a, const TangentRows& b, int u, int hi, int W, float* La, float* Lb,
                                 float* outa, float* outb, BoxChain& ca, BoxChain& cb) {
  __m256 sa = _mm256_loadu_ps(ca.s), sb = _mm256_loadu_ps(cb.s);
  box_advance2(La, Lb, W, a.h, outa, outb, ca, cb, sa, sb, u);
  while (u + 8 <= hi) {
    tangents(a, u, u + 8, La);
    u = tangents(b, u, u + 8, Lb);
    box_advance2(La, Lb, W, a.h, outa, outb, ca, cb, sa, sb, u);
  }
  _mm256_storeu_ps(ca.s, sa);
  _mm256_storeu_ps(cb.s, sb);
  return u;
}

BINPICK_AVX2 void box_finish2(const float* La, const float* Lb, int W, int h, float* outa, float* outb, BoxChain& ca,
                              BoxChain& cb) {
  __m256 sa = _mm256_loadu_ps(ca.s), sb = _mm256_loadu_ps(cb.s);
  box_advance2(La, Lb, W, h, outa, outb, ca, cb, sa, sb, W);
  _mm256_storeu_ps(ca.s, sa);
  _mm256_storeu_ps(cb.s, sb);
}

BINPICK_AVX2 void slide(float* a, const float* s, const float* e, std::size_t n) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8)
    _mm256_storeu_ps(a + k, _mm256_add_ps(_mm256_sub_ps(_mm256_loadu_ps(a + k), _mm256_loadu_ps(s + k)), _mm256_loadu_ps(e + k)));
  for (; k < n; ++k) a[k] = (a[k] - s[k]) + e[k];
}

BINPICK_AVX2 void add(float* a, const float* e, std::size_t n) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) _mm256_storeu_ps(a + k, _mm256_add_ps(_mm256_loadu_ps(a + k), _mm256_loadu_ps(e + k)));
  for (; k < n; ++k) a[k] += e[k];
}

BINPICK_AVX2 void sub(float* a, const float* s, std::size_t n) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) _mm256_storeu_ps(a + k, _mm256_sub_ps(_mm256_loadu_ps(a + k), _mm256_loadu_ps(s + k)));
  for (; k < n; ++k) a[k] -= s[k];
}

BINPICK_AVX2 int normals_row(float* a, const float* sub_row, const float* add_row, const float* points_xyz, int W,
                             float min_count, float* normals_xyz) {
  const __m256 zero = _mm256_setzero_ps(), sign = _mm256_set1_ps(-0.0f);
  const __m256 minc = _mm256_set1_ps(min_count), tiny = _mm256_set1_ps(1e-12f);
  int u = 0;
  for (; u + 8 <= W; u += 8) {
    __m256 c[8];
    const float* q = a + static_cast<std::size_t>(u) * 8;
    for (int k = 0; k < 8; ++k) c[k] = _mm256_loadu_ps(q + 8 * k);
    // The window's slide for the next row, while these sums are in registers: (a - s) + e.
    float* qa = a + static_cast<std::size_t>(u) * 8;
    const std::size_t o = static_cast<std::size_t>(u) * 8;
    if (sub_row != nullptr && add_row != nullptr) {
      for (int k = 0; k < 8; ++k)
        _mm256_storeu_ps(qa + 8 * k, _mm256_add_ps(_mm256_sub_ps(c[k], _mm256_loadu_ps(sub_row + o + 8 * k)),
                                                   _mm256_loadu_ps(add_row + o + 8 * k)));
    } else if (add_row != nullptr) {
      for (int k = 0; k < 8; ++k) _mm256_storeu_ps(qa + 8 * k, _mm256_add_ps(c[k], _mm256_loadu_ps(add_row + o + 8 * k)));
    } else if (sub_row != nullptr) {
      for (int k = 0; k < 8; ++k) _mm256_storeu_ps(qa + 8 * k, _mm256_sub_ps(c[k], _mm256_loadu_ps(sub_row + o + 8 * k)));
    }
    transpose8(c);  // du x, y, z, dv x, y, z and the two counts of the eight pixels
    const __m256 ax = c[0], ay = c[1], az = c[2], bx = c[3], by = c[4], bz = c[5], cu = c[6], cv = c[7];
    const __m256 nx = _mm256_sub_ps(_mm256_mul_ps(ay, bz), _mm256_mul_ps(az, by));
    const __m256 ny = _mm256_sub_ps(_mm256_mul_ps(az, bx), _mm256_mul_ps(ax, bz));
    const __m256 nz = _mm256_sub_ps(_mm256_mul_ps(ax, by), _mm256_mul_ps(ay, bx));
    const __m256 len =
        _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(nx, nx), _mm256_add_ps(_mm256_mul_ps(ny, ny), _mm256_mul_ps(nz, nz))));
    __m256 px, py, pz;
    load_xyz8(points_xyz + 3 * static_cast<std::size_t>(u), px, py, pz);
    const __m256 finite = _mm256_cmp_ps(_mm256_sub_ps(pz, pz), zero, _CMP_EQ_OQ);
    const __m256 valid = _mm256_and_ps(_mm256_and_ps(finite, _mm256_cmp_ps(len, tiny, _CMP_GT_OS)),
                                       _mm256_and_ps(_mm256_cmp_ps(cu, minc, _CMP_NLT_US), _mm256_cmp_ps(cv, minc, _CMP_NLT_US)));
    __m256 ux = _mm256_div_ps(nx, len), uy = _mm256_div_ps(ny, len), uz = _mm256_div_ps(nz, len);
    const __m256 dot = _mm256_add_ps(_mm256_mul_ps(ux, px), _mm256_add_ps(_mm256_mul_ps(uy, py), _mm256_mul_ps(uz, pz)));
    const __m256 flip = _mm256_and_ps(_mm256_cmp_ps(dot, zero, _CMP_GT_OS), sign);
    ux = _mm256_xor_ps(ux, flip);
    uy = _mm256_xor_ps(uy, flip);
    uz = _mm256_xor_ps(uz, flip);
    store_xyz8(or_nan(valid, ux), or_nan(valid, uy), or_nan(valid, uz), normals_xyz + 3 * static_cast<std::size_t>(u));
  }
  return u;
}

BINPICK_AVX2 int bin_row(const float* r0, const float* r1, const float* n0, const float* n1, int cells, float ifx,
                         float* points_xyz, float* normals_xyz) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), vifx = _mm256_set1_ps(ifx);
  const __m256 four = _mm256_set1_ps(4.0f), slack = _mm256_set1_ps(0.003f), agree = _mm256_set1_ps(0.9f);
  int c = 0;
  for (; c + 8 <= cells; c += 8) {
    // The cell's four pixels in compute_binned_normals()' order: row 0 left, right, row 1 left, right.
    __m256 p[4][3], nrm[4][3];
    const std::size_t o = 6 * static_cast<std::size_t>(c);
    load_pairs8(r0 + o, p[0], p[1]);
    load_pairs8(r1 + o, p[2], p[3]);
    load_pairs8(n0 + o, nrm[0], nrm[1]);
    load_pairs8(n1 + o, nrm[2], nrm[3]);
    __m256 zmin = _mm256_set1_ps(std::numeric_limits<float>::infinity());
    for (int k = 0; k < 4; ++k) zmin = _mm256_min_ps(p[k][2], zmin);  // (z < zmin ? z : zmin): NaN never wins
    const __m256 finite = _mm256_cmp_ps(_mm256_sub_ps(zmin, zmin), zero, _CMP_EQ_OQ);
    // jump_tolerance(zmin, ifx, 1): 1·z is z.
    const __m256 tol = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(zmin, vifx), four), slack);
    // Masked sums add +0 where a pixel is left out; the sums start at +0 and never become -0, so
    // that is the scalar loop's skipped addition.
    __m256 s[3] = {zero, zero, zero}, ns[3] = {zero, zero, zero}, n = zero, nn = zero;
    for (int k = 0; k < 4; ++k) {
      const __m256 in = _mm256_and_ps(finite, _mm256_cmp_ps(_mm256_sub_ps(p[k][2], zmin), tol, _CMP_LT_OS));
      const __m256 has = _mm256_and_ps(in, _mm256_cmp_ps(_mm256_sub_ps(nrm[k][2], nrm[k][2]), zero, _CMP_EQ_OQ));
      for (int d = 0; d < 3; ++d) {
        s[d] = _mm256_add_ps(s[d], _mm256_and_ps(in, p[k][d]));
        ns[d] = _mm256_add_ps(ns[d], _mm256_and_ps(has, nrm[k][d]));
      }
      n = _mm256_add_ps(n, _mm256_and_ps(in, one));
      nn = _mm256_add_ps(nn, _mm256_and_ps(has, one));
    }
    const __m256 some = _mm256_cmp_ps(n, zero, _CMP_GT_OS);
    store_xyz8(or_nan(some, _mm256_div_ps(s[0], n)), or_nan(some, _mm256_div_ps(s[1], n)), or_nan(some, _mm256_div_ps(s[2], n)),
               points_xyz + 3 * static_cast<std::size_t>(c));
    // Eigen's norm() of a 3-vector: x² + (y² + z²).
    const __m256 len = _mm256_sqrt_ps(
        _mm256_add_ps(_mm256_mul_ps(ns[0], ns[0]), _mm256_add_ps(_mm256_mul_ps(ns[1], ns[1]), _mm256_mul_ps(ns[2], ns[2]))));
    const __m256 keep =
        _mm256_and_ps(_mm256_cmp_ps(nn, zero, _CMP_GT_OS), _mm256_cmp_ps(len, _mm256_mul_ps(agree, nn), _CMP_GT_OS));
    store_xyz8(or_nan(keep, _mm256_div_ps(ns[0], len)), or_nan(keep, _mm256_div_ps(ns[1], len)),
               or_nan(keep, _mm256_div_ps(ns[2], len)), normals_xyz + 3 * static_cast<std::size_t>(c));
  }
  return c;
}

}  // namespace binpick::recognition::detail::avx2

#endif  // BINPICK_NORMALS_AVX2
