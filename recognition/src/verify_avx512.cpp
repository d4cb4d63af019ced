// depth_support() eight samples at a time (AVX-512F/DQ/VL): posed, projected and rounded in a first
// pass that compacts the samples facing the camera inside the image, whose depths a second pass
// reads eight at a time (full vectors; scalar loads, which beat a gather instruction on Zen).
// No fused multiply-add: the products and sums are those of the SSE2 path in the same order
// (verify_detail.hpp), and contraction is off for this file (the target allows FMA instructions).
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include "verify_simd.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace binpick::recognition::detail {

__attribute__((target("avx512f,avx512dq,avx512vl,avx2"))) SupportCounts depth_support_avx512(const SupportKernelArgs& a) {
  const auto [X, Y, Z, NX, NY, NZ] = column_pointers(a.x, a.stride);
  const __m512d r00 = _mm512_set1_pd(a.R[0]), r01 = _mm512_set1_pd(a.R[1]), r02 = _mm512_set1_pd(a.R[2]);
  const __m512d r10 = _mm512_set1_pd(a.R[3]), r11 = _mm512_set1_pd(a.R[4]), r12 = _mm512_set1_pd(a.R[5]);
  const __m512d r20 = _mm512_set1_pd(a.R[6]), r21 = _mm512_set1_pd(a.R[7]), r22 = _mm512_set1_pd(a.R[8]);
  const __m512d tx = _mm512_set1_pd(a.t[0]), ty = _mm512_set1_pd(a.t[1]), tz = _mm512_set1_pd(a.t[2]);
  const __m512d fx = _mm512_set1_pd(a.fx), fy = _mm512_set1_pd(a.fy), cx = _mm512_set1_pd(a.cx), cy = _mm512_set1_pd(a.cy);
  const DepthImage& depth = *a.depth;
  const __m512d u_hi = _mm512_set1_pd(depth.width - 0.5), v_hi = _mm512_set1_pd(depth.height - 0.5);
  const __m512d lo = _mm512_set1_pd(-0.5), half = _mm512_set1_pd(0.5), one = _mm512_set1_pd(1.0);
  const __m512d z_min = _mm512_set1_pd(1e-3), zero = _mm512_setzero_pd();
  const __m512d width = _mm512_set1_pd(static_cast<double>(depth.width));
  const __m512d tol = _mm512_set1_pd(a.inlier_tol), margin = _mm512_set1_pd(a.through_margin);
  const __m512d inf = _mm512_set1_pd(HUGE_VAL);
  const float* image = depth.depth.data();
  std::int32_t* pixels = a.pixels;
  SupportCounts c;
  int n_through = 0, kept = 0;
  for (std::size_t r = 0; r < a.range_count; ++r) {
    const std::uint32_t begin = a.ranges[2 * r], end = a.ranges[2 * r + 1];
    for (std::uint32_t i = begin; i < end; i += 8) {
      const __mmask8 valid = end - i >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (end - i)) - 1u);
      const __m512d x = _mm512_loadu_pd(X + i), y = _mm512_loadu_pd(Y + i), z = _mm512_loadu_pd(Z + i);
      const __m512d px =
          _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r00, x), _mm512_mul_pd(r01, y)), _mm512_mul_pd(r02, z)), tx);
      const __m512d py =
          _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r10, x), _mm512_mul_pd(r11, y)), _mm512_mul_pd(r12, z)), ty);
      const __m512d pz =
          _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r20, x), _mm512_add_pd(_mm512_mul_pd(r21, y), _mm512_mul_pd(r22, z))), tz);
      const __m512d na = _mm512_loadu_pd(NX + i), nb = _mm512_loadu_pd(NY + i), nc = _mm512_loadu_pd(NZ + i);
      const __m512d nx = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r00, na), _mm512_mul_pd(r01, nb)), _mm512_mul_pd(r02, nc));
      const __m512d ny = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r10, na), _mm512_mul_pd(r11, nb)), _mm512_mul_pd(r12, nc));
      const __m512d nz = _mm512_add_pd(_mm512_mul_pd(r20, na), _mm512_add_pd(_mm512_mul_pd(r21, nb), _mm512_mul_pd(r22, nc)));
      const __m512d dot = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(nx, px), _mm512_mul_pd(ny, py)), _mm512_mul_pd(nz, pz));
      const __m512d uf = _mm512_add_pd(_mm512_div_pd(_mm512_mul_pd(fx, px), pz), cx);
      const __m512d vf = _mm512_add_pd(_mm512_div_pd(_mm512_mul_pd(fy, py), pz), cy);
      // !(z <= 1e-3) and !(dot >= 0): unordered compares, as the scalar negations.
      __mmask8 inside = _mm512_mask_cmp_pd_mask(valid, pz, z_min, _CMP_NLE_UQ);
      inside = _mm512_mask_cmp_pd_mask(inside, dot, zero, _CMP_NGE_UQ);
      inside = _mm512_mask_cmp_pd_mask(inside, uf, lo, _CMP_GT_OQ);
      inside = _mm512_mask_cmp_pd_mask(inside, uf, u_hi, _CMP_LT_OQ);
      inside = _mm512_mask_cmp_pd_mask(inside, vf, lo, _CMP_GT_OQ);
      inside = _mm512_mask_cmp_pd_mask(inside, vf, v_hi, _CMP_LT_OQ);
      if (inside == 0) continue;
      // round_half_away(): truncate, then add one where the exact remainder is >= 0.5.
      const __m512d ut = _mm512_maskz_roundscale_pd(0xff, uf, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
      const __m512d vt = _mm512_maskz_roundscale_pd(0xff, vf, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
      const __m512d ur = _mm512_mask_add_pd(ut, _mm512_cmp_pd_mask(_mm512_sub_pd(uf, ut), half, _CMP_GE_OQ), ut, one);
      const __m512d vr = _mm512_mask_add_pd(vt, _mm512_cmp_pd_mask(_mm512_sub_pd(vf, vt), half, _CMP_GE_OQ), vt, one);
      // v·width + u is an integer below 2^31: exact in double.
      const __m256i pixel = _mm512_maskz_cvttpd_epi32(0xff, _mm512_add_pd(_mm512_mul_pd(vr, width), ur));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(a.kept_pixels + kept), _mm256_maskz_compress_epi32(inside, pixel));
      _mm512_storeu_pd(a.kept_z + kept, _mm512_maskz_compress_pd(inside, pz));
      kept += __builtin_popcount(inside);
    }
  }
  c.facing = kept;
  // Second pass: the depths of the kept samples, eight full lanes at a time. The see-through
  // candidates are compacted into the same buffers behind the read position (n_through <= k).
  for (int k = 0; k < kept; k += 8) {
    const __mmask8 valid = kept - k >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (kept - k)) - 1u);
    const __m256i pixel = _mm256_maskz_loadu_epi32(valid, a.kept_pixels + k);
    const __m512d pz = _mm512_maskz_loadu_pd(valid, a.kept_z + k);
    // Eight scalar loads: faster here than a gather instruction (measured on Zen).
    alignas(32) std::int32_t at[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), pixel);
    const __m256 zf = _mm256_set_ps(image[at[7]], image[at[6]], image[at[5]], image[at[4]], image[at[3]], image[at[2]],
                                    image[at[1]], image[at[0]]);
    const __m512d zd = _mm512_maskz_cvtps_pd(0xff, zf);
    const __m512d dz = _mm512_sub_pd(zd, pz);
    const __mmask8 finite = _mm512_mask_cmp_pd_mask(valid, _mm512_abs_pd(zd), inf, _CMP_LT_OQ);
    const __mmask8 inlier = _mm512_mask_cmp_pd_mask(valid, _mm512_abs_pd(dz), tol, _CMP_LE_OQ);
    const __mmask8 through = _mm512_mask_cmp_pd_mask(finite & static_cast<__mmask8>(~inlier), dz, margin, _CMP_GT_OQ);
    c.measured += __builtin_popcount(finite);
    const int n_in = __builtin_popcount(inlier);
    c.inliers += n_in;
    if (pixels != nullptr) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(pixels), _mm256_maskz_compress_epi32(inlier, pixel));
      pixels += n_in;
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(a.kept_pixels + n_through), _mm256_maskz_compress_epi32(through, pixel));
    _mm512_storeu_pd(a.kept_z + n_through, _mm512_maskz_compress_pd(through, pz));
    n_through += __builtin_popcount(through);
  }
  // The 3x3 test of farther_around(), rows of four pixels masked to three inside the image.
  for (int k = 0; k < n_through; ++k) {
    const int pixel = a.kept_pixels[k], v = pixel / depth.width, u = pixel - v * depth.width;
    const double z_limit = a.kept_z[k] + a.through_margin;
    if (u > 0 && v > 0 && u + 1 < depth.width && v + 1 < depth.height) {
      const __m256d limit = _mm256_set1_pd(z_limit), inf4 = _mm256_set1_pd(HUGE_VAL), sign = _mm256_set1_pd(-0.0);
      const float* row = image + pixel - depth.width - 1;
      __m256d nearer = _mm256_setzero_pd();
      for (int dv = 0; dv < 3; ++dv, row += depth.width) {
        const __m256d zr = _mm256_cvtps_pd(_mm_maskz_loadu_ps(0x7, row));
        nearer = _mm256_or_pd(nearer, _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, zr), inf4, _CMP_LT_OQ),
                                                    _mm256_cmp_pd(zr, limit, _CMP_LE_OQ)));
      }
      // The masked fourth lane reads 0: finite and below any limit, so it is left out.
      c.through += (_mm256_movemask_pd(nearer) & 0x7) == 0;
    } else {
      c.through += farther_around(depth, u, v, z_limit);
    }
  }
  return c;
}

__attribute__((target("avx512f,avx512dq,avx512vl,avx2"))) void search_keep_avx512(const SearchKeepArgs& a) {
  const auto [X, Y, Z, NX, NY, NZ] = column_pointers(a.x, a.stride);
  const __m512d r00 = _mm512_set1_pd(a.R[0]), r01 = _mm512_set1_pd(a.R[1]), r02 = _mm512_set1_pd(a.R[2]);
  const __m512d r10 = _mm512_set1_pd(a.R[3]), r11 = _mm512_set1_pd(a.R[4]), r12 = _mm512_set1_pd(a.R[5]);
  const __m512d r20 = _mm512_set1_pd(a.R[6]), r21 = _mm512_set1_pd(a.R[7]), r22 = _mm512_set1_pd(a.R[8]);
  const __m512d tx = _mm512_set1_pd(a.t[0]), ty = _mm512_set1_pd(a.t[1]), tz = _mm512_set1_pd(a.t[2]);
  const __m512d cx = _mm512_set1_pd(a.centre[0]), cy = _mm512_set1_pd(a.centre[1]), cz = _mm512_set1_pd(a.centre[2]);
  const __m512d turn = _mm512_set1_pd(a.max_turn), shift = _mm512_set1_pd(a.max_shift);
  const __m512d rounding = _mm512_set1_pd(1e-3), pi = _mm512_set1_pd(M_PI), right = _mm512_set1_pd(0.5 * M_PI);
  for (std::size_t i = 0; i < a.count; i += 8) {
    const __m512d x = _mm512_loadu_pd(X + i), y = _mm512_loadu_pd(Y + i), z = _mm512_loadu_pd(Z + i);
    const __m512d px =
        _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r00, x), _mm512_mul_pd(r01, y)), _mm512_mul_pd(r02, z)), tx);
    const __m512d py =
        _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r10, x), _mm512_mul_pd(r11, y)), _mm512_mul_pd(r12, z)), ty);
    const __m512d pz =
        _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r20, x), _mm512_mul_pd(r21, y)), _mm512_mul_pd(r22, z)), tz);
    const __m512d dist = _mm512_maskz_sqrt_pd(
        0xff, _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(px, px), _mm512_mul_pd(py, py)), _mm512_mul_pd(pz, pz)));
    const __m512d ex = _mm512_sub_pd(px, cx), ey = _mm512_sub_pd(py, cy), ez = _mm512_sub_pd(pz, cz);
    const __m512d moved = _mm512_add_pd(
        _mm512_mul_pd(turn, _mm512_maskz_sqrt_pd(0xff, _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(ex, ex), _mm512_mul_pd(ey, ey)),
                                                                     _mm512_mul_pd(ez, ez)))),
        shift);
    const __mmask8 far = _mm512_cmp_pd_mask(dist, moved, _CMP_GT_OQ);
    const __m512d spread = _mm512_add_pd(_mm512_add_pd(turn, _mm512_div_pd(moved, _mm512_sub_pd(dist, moved))), rounding);
    const __m512d reach = _mm512_mask_blend_pd(far, pi, spread);
    const __m512d na = _mm512_loadu_pd(NX + i), nb = _mm512_loadu_pd(NY + i), nc = _mm512_loadu_pd(NZ + i);
    const __m512d nx = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r00, na), _mm512_mul_pd(r01, nb)), _mm512_mul_pd(r02, nc));
    const __m512d ny = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r10, na), _mm512_mul_pd(r11, nb)), _mm512_mul_pd(r12, nc));
    const __m512d nz = _mm512_add_pd(_mm512_mul_pd(r20, na), _mm512_add_pd(_mm512_mul_pd(r21, nb), _mm512_mul_pd(r22, nc)));
    const __m512d dot = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(nx, px), _mm512_mul_pd(ny, py)), _mm512_mul_pd(nz, pz));
    const __mmask8 keep =
        _mm512_cmp_pd_mask(reach, right, _CMP_GE_OQ) | _mm512_cmp_pd_mask(dot, _mm512_mul_pd(reach, dist), _CMP_LT_OQ);
    a.keep[i / 8] = static_cast<std::uint8_t>(keep);
  }
}

}  // namespace binpick::recognition::detail
#endif
