// The AVX2 kernels of features_avx2.hpp. Every function carries target("avx2") itself (no FMA) and
// touches only raw numbers, so no inline function of a header is compiled for AVX2.
#include "features_avx2.hpp"

#if defined(BINPICK_FEATURES_AVX2)

#include <immintrin.h>

#define BINPICK_AVX2 __attribute__((target("avx2")))

namespace binpick::recognition::detail::avx2 {

namespace {

BINPICK_AVX2 inline void transpose4(__m256d& a, __m256d& b, __m256d& c, __m256d& d) {
  const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
  const __m256d t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
  a = _mm256_permute2f128_pd(t0, t2, 0x20);
  b = _mm256_permute2f128_pd(t1, t3, 0x20);
  c = _mm256_permute2f128_pd(t0, t2, 0x31);
  d = _mm256_permute2f128_pd(t1, t3, 0x31);
}

}  // namespace

BINPICK_AVX2 void cylinder_normal_equations(const float* points, const int* px, std::size_t n, const double* axis,
                                            const double* a1, const double* a2, const double* c, double r, double* A, double* g) {
  // Four points' residual and Jacobian in the lanes (the scalar loop's expressions), then added
  // point by point: the full symmetric 5×5 in rows of four (J[a]·J[b] = J[b]·J[a] exactly), so
  // each sum sees the same additions in the same order as the scalar loop's upper triangle.
  const __m256d ax = _mm256_set1_pd(axis[0]), ay = _mm256_set1_pd(axis[1]), az = _mm256_set1_pd(axis[2]);
  const __m256d b1x = _mm256_set1_pd(a1[0]), b1y = _mm256_set1_pd(a1[1]), b1z = _mm256_set1_pd(a1[2]);
  const __m256d b2x = _mm256_set1_pd(a2[0]), b2y = _mm256_set1_pd(a2[1]), b2z = _mm256_set1_pd(a2[2]);
  const __m256d cx = _mm256_set1_pd(c[0]), cy = _mm256_set1_pd(c[1]), cz = _mm256_set1_pd(c[2]);
  const __m256d vr = _mm256_set1_pd(r), one = _mm256_set1_pd(1.0), tiny = _mm256_set1_pd(1e-18);
  const __m256d sign = _mm256_set1_pd(-0.0);
  __m256d R0 = _mm256_loadu_pd(A + 0);  // A[0][0..3]
  __m256d R1 = _mm256_setr_pd(0.0, A[5], A[6], A[7]);
  __m256d R2 = _mm256_setr_pd(0.0, 0.0, A[9], A[10]);
  __m256d R3 = _mm256_setr_pd(0.0, 0.0, 0.0, A[12]);
  __m256d C4 = _mm256_setr_pd(A[4], A[8], A[11], A[13]);  // A[0..3][4]
  double A44 = A[14];
  __m256d G = _mm256_loadu_pd(g);
  double g4 = g[4];
  const double J4 = -1.0;
  const __m256d vJ4 = _mm256_set1_pd(J4);
  std::size_t k = 0;
  const auto point = [&](__m256d J, double res) BINPICK_AVX2 {
    R0 = _mm256_add_pd(R0, _mm256_mul_pd(_mm256_permute4x64_pd(J, 0x00), J));
    R1 = _mm256_add_pd(R1, _mm256_mul_pd(_mm256_permute4x64_pd(J, 0x55), J));
    R2 = _mm256_add_pd(R2, _mm256_mul_pd(_mm256_permute4x64_pd(J, 0xAA), J));
    R3 = _mm256_add_pd(R3, _mm256_mul_pd(_mm256_permute4x64_pd(J, 0xFF), J));
    C4 = _mm256_add_pd(C4, _mm256_mul_pd(J, vJ4));
    A44 += J4 * J4;
    G = _mm256_add_pd(G, _mm256_mul_pd(J, _mm256_set1_pd(res)));
    g4 += J4 * res;
  };
  for (; k + 4 <= n; k += 4) {
    const float* p0 = points + 3 * static_cast<std::size_t>(px[k]);
    const float* p1 = points + 3 * static_cast<std::size_t>(px[k + 1]);
    const float* p2 = points + 3 * static_cast<std::size_t>(px[k + 2]);
    const float* p3 = points + 3 * static_cast<std::size_t>(px[k + 3]);
    const __m256d wx = _mm256_sub_pd(_mm256_setr_pd(p0[0], p1[0], p2[0], p3[0]), cx);
    const __m256d wy = _mm256_sub_pd(_mm256_setr_pd(p0[1], p1[1], p2[1], p3[1]), cy);
    const __m256d wz = _mm256_sub_pd(_mm256_setr_pd(p0[2], p1[2], p2[2], p3[2]), cz);
    const __m256d wa = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wx, ax), _mm256_mul_pd(wy, ay)), _mm256_mul_pd(wz, az));
    const __m256d w1 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wx, b1x), _mm256_mul_pd(wy, b1y)), _mm256_mul_pd(wz, b1z));
    const __m256d w2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wx, b2x), _mm256_mul_pd(wy, b2y)), _mm256_mul_pd(wz, b2z));
    const __m256d rho2 = _mm256_add_pd(_mm256_mul_pd(w1, w1), _mm256_mul_pd(w2, w2));
    const int ok = _mm256_movemask_pd(_mm256_cmp_pd(rho2, tiny, _CMP_GT_OQ));
    const __m256d rho = _mm256_sqrt_pd(rho2), inv_rho = _mm256_div_pd(one, rho);
    const __m256d ea1 = _mm256_mul_pd(w1, inv_rho), ea2 = _mm256_mul_pd(w2, inv_rho);
    const __m256d nwa = _mm256_xor_pd(wa, sign);
    __m256d j0 = _mm256_mul_pd(nwa, ea1), j1 = _mm256_mul_pd(nwa, ea2);
    __m256d j2 = _mm256_xor_pd(ea1, sign), j3 = _mm256_xor_pd(ea2, sign);
    alignas(32) double res[4];
    _mm256_store_pd(res, _mm256_sub_pd(rho, vr));
    transpose4(j0, j1, j2, j3);  // now point by point
    if (ok & 1) point(j0, res[0]);
    if (ok & 2) point(j1, res[1]);
    if (ok & 4) point(j2, res[2]);
    if (ok & 8) point(j3, res[3]);
  }
  for (; k < n; ++k) {
    const float* p = points + 3 * static_cast<std::size_t>(px[k]);
    const double wx = p[0] - c[0], wy = p[1] - c[1], wz = p[2] - c[2];
    const double wa = wx * axis[0] + wy * axis[1] + wz * axis[2];
    const double w1 = wx * a1[0] + wy * a1[1] + wz * a1[2], w2 = wx * a2[0] + wy * a2[1] + wz * a2[2];
    const double rho2 = w1 * w1 + w2 * w2;
    if (!(rho2 > 1e-18)) continue;
    const double rho = __builtin_sqrt(rho2), inv_rho = 1.0 / rho;
    const double ea1 = w1 * inv_rho, ea2 = w2 * inv_rho;
    point(_mm256_setr_pd(-wa * ea1, -wa * ea2, -ea1, -ea2), rho - r);
  }
  alignas(32) double row[4];
  _mm256_store_pd(row, R0);
  for (int b = 0; b < 4; ++b) A[b] = row[b];
  _mm256_store_pd(row, R1);
  A[5] = row[1], A[6] = row[2], A[7] = row[3];
  _mm256_store_pd(row, R2);
  A[9] = row[2], A[10] = row[3];
  _mm256_store_pd(row, R3);
  A[12] = row[3];
  _mm256_store_pd(row, C4);
  A[4] = row[0], A[8] = row[1], A[11] = row[2], A[13] = row[3];
  A[14] = A44;
  _mm256_storeu_pd(g, G);
  g[4] = g4;
}

}  // namespace binpick::recognition::detail::avx2

#endif  // BINPICK_FEATURES_AVX2
