// depth_support() four samples at a time (AVX2): posed, projected and rounded in a first pass that
// compacts the samples facing the camera inside the image, whose depths a second pass reads.
// No fused multiply-add: the products and sums are those of the SSE2 path in the same order
// (verify_detail.hpp); the target has no FMA and contraction is off for this file besides.
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include "verify_simd.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace binpick::recognition::detail {

namespace {

// For each 4-bit mask, the byte shuffle that moves the selected 32-bit lanes to the front in order.
struct CompressTable {
  alignas(16) std::uint8_t shuffle[16][16];
  constexpr CompressTable() : shuffle() {
    for (int m = 0; m < 16; ++m) {
      int out = 0;
      for (int lane = 0; lane < 4; ++lane)
        if (m & (1 << lane)) {
          for (int b = 0; b < 4; ++b) shuffle[m][4 * out + b] = static_cast<std::uint8_t>(4 * lane + b);
          ++out;
        }
      for (; out < 4; ++out)
        for (int b = 0; b < 4; ++b) shuffle[m][4 * out + b] = 0x80;  // zero
    }
  }
};
constexpr CompressTable kCompress;

// For each 4-bit mask, the 32-bit lane permutation that moves the selected 64-bit lanes to the front.
struct CompressTablePd {
  alignas(32) std::int32_t index[16][8];
  constexpr CompressTablePd() : index() {
    for (int m = 0; m < 16; ++m) {
      int out = 0;
      for (int lane = 0; lane < 4; ++lane)
        if (m & (1 << lane)) {
          index[m][2 * out] = 2 * lane;
          index[m][2 * out + 1] = 2 * lane + 1;
          ++out;
        }
      for (; out < 4; ++out) index[m][2 * out] = index[m][2 * out + 1] = 0;
    }
  }
};
constexpr CompressTablePd kCompressPd;

__attribute__((target("avx2"))) inline __m128i compress_epi32(__m128i v, int mask) {
  return _mm_shuffle_epi8(v, _mm_load_si128(reinterpret_cast<const __m128i*>(kCompress.shuffle[mask])));
}

__attribute__((target("avx2"))) inline __m256d compress_pd(__m256d v, int mask) {
  const __m256i order = _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompressPd.index[mask]));
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), order));
}

}  // namespace

__attribute__((target("avx2"))) SupportCounts depth_support_avx2(const SupportKernelArgs& a) {
  const auto [X, Y, Z, NX, NY, NZ] = column_pointers(a.x, a.stride);
  const __m256d r00 = _mm256_set1_pd(a.R[0]), r01 = _mm256_set1_pd(a.R[1]), r02 = _mm256_set1_pd(a.R[2]);
  const __m256d r10 = _mm256_set1_pd(a.R[3]), r11 = _mm256_set1_pd(a.R[4]), r12 = _mm256_set1_pd(a.R[5]);
  const __m256d r20 = _mm256_set1_pd(a.R[6]), r21 = _mm256_set1_pd(a.R[7]), r22 = _mm256_set1_pd(a.R[8]);
  const __m256d tx = _mm256_set1_pd(a.t[0]), ty = _mm256_set1_pd(a.t[1]), tz = _mm256_set1_pd(a.t[2]);
  const __m256d fx = _mm256_set1_pd(a.fx), fy = _mm256_set1_pd(a.fy), cx = _mm256_set1_pd(a.cx), cy = _mm256_set1_pd(a.cy);
  const DepthImage& depth = *a.depth;
  const __m256d u_hi = _mm256_set1_pd(depth.width - 0.5), v_hi = _mm256_set1_pd(depth.height - 0.5);
  const __m256d lo = _mm256_set1_pd(-0.5), half = _mm256_set1_pd(0.5), one = _mm256_set1_pd(1.0);
  const __m256d z_min = _mm256_set1_pd(1e-3), zero = _mm256_setzero_pd();
  const __m256d width = _mm256_set1_pd(static_cast<double>(depth.width));
  const __m256d tol = _mm256_set1_pd(a.inlier_tol), margin = _mm256_set1_pd(a.through_margin);
  const __m256d inf = _mm256_set1_pd(HUGE_VAL);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256i lane = _mm256_set_epi64x(3, 2, 1, 0);
  const float* image = depth.depth.data();
  std::int32_t* pixels = a.pixels;
  SupportCounts c;
  int n_through = 0, kept = 0;
  for (std::size_t r = 0; r < a.range_count; ++r) {
    const std::uint32_t begin = a.ranges[2 * r], end = a.ranges[2 * r + 1];
    for (std::uint32_t i = begin; i < end; i += 4) {
      const __m256d valid = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(end - i), lane));
      const __m256d x = _mm256_loadu_pd(X + i), y = _mm256_loadu_pd(Y + i), z = _mm256_loadu_pd(Z + i);
      const __m256d px =
          _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r00, x), _mm256_mul_pd(r01, y)), _mm256_mul_pd(r02, z)), tx);
      const __m256d py =
          _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r10, x), _mm256_mul_pd(r11, y)), _mm256_mul_pd(r12, z)), ty);
      const __m256d pz =
          _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r20, x), _mm256_add_pd(_mm256_mul_pd(r21, y), _mm256_mul_pd(r22, z))), tz);
      const __m256d na = _mm256_loadu_pd(NX + i), nb = _mm256_loadu_pd(NY + i), nc = _mm256_loadu_pd(NZ + i);
      const __m256d nx = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r00, na), _mm256_mul_pd(r01, nb)), _mm256_mul_pd(r02, nc));
      const __m256d ny = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r10, na), _mm256_mul_pd(r11, nb)), _mm256_mul_pd(r12, nc));
      const __m256d nz = _mm256_add_pd(_mm256_mul_pd(r20, na), _mm256_add_pd(_mm256_mul_pd(r21, nb), _mm256_mul_pd(r22, nc)));
      const __m256d dot = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, px), _mm256_mul_pd(ny, py)), _mm256_mul_pd(nz, pz));
      const __m256d uf = _mm256_add_pd(_mm256_div_pd(_mm256_mul_pd(fx, px), pz), cx);
      const __m256d vf = _mm256_add_pd(_mm256_div_pd(_mm256_mul_pd(fy, py), pz), cy);
      // !(z <= 1e-3) and !(dot >= 0): unordered compares, as the scalar negations.
      __m256d in = _mm256_and_pd(valid, _mm256_cmp_pd(pz, z_min, _CMP_NLE_UQ));
      in = _mm256_and_pd(in, _mm256_cmp_pd(dot, zero, _CMP_NGE_UQ));
      in = _mm256_and_pd(in, _mm256_and_pd(_mm256_cmp_pd(uf, lo, _CMP_GT_OQ), _mm256_cmp_pd(uf, u_hi, _CMP_LT_OQ)));
      in = _mm256_and_pd(in, _mm256_and_pd(_mm256_cmp_pd(vf, lo, _CMP_GT_OQ), _mm256_cmp_pd(vf, v_hi, _CMP_LT_OQ)));
      const int inside = _mm256_movemask_pd(in);
      if (inside == 0) continue;
      // round_half_away(): truncate, then add one where the exact remainder is >= 0.5.
      const __m256d ut = _mm256_round_pd(uf, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
      const __m256d vt = _mm256_round_pd(vf, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
      const __m256d ur = _mm256_add_pd(ut, _mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(uf, ut), half, _CMP_GE_OQ), one));
      const __m256d vr = _mm256_add_pd(vt, _mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(vf, vt), half, _CMP_GE_OQ), one));
      // v·width + u is an integer below 2^31: exact in double.
      const __m128i pixel = _mm256_cvttpd_epi32(_mm256_add_pd(_mm256_mul_pd(vr, width), ur));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(a.kept_pixels + kept), compress_epi32(pixel, inside));
      _mm256_storeu_pd(a.kept_z + kept, compress_pd(pz, inside));
      kept += __builtin_popcount(inside);
    }
  }
  c.facing = kept;
  // Second pass: the depths of the kept samples, four full lanes at a time, by scalar loads (faster
  // than a gather instruction on Zen). The see-through candidates are compacted into the same
  // buffers behind the read position (n_through <= k).
  const __m128i lane32 = _mm_set_epi32(3, 2, 1, 0);
  for (int k = 0; k < kept; k += 4) {
    const __m128i valid32 = _mm_cmpgt_epi32(_mm_set1_epi32(kept - k), lane32);
    const __m256d valid = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(valid32));
    const __m128i pixel = _mm_and_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a.kept_pixels + k)), valid32);
    const __m256d pz = _mm256_loadu_pd(a.kept_z + k);
    alignas(16) std::int32_t at[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(at), pixel);
    const __m256d zd = _mm256_cvtps_pd(_mm_set_ps(image[at[3]], image[at[2]], image[at[1]], image[at[0]]));
    const __m256d dz = _mm256_sub_pd(zd, pz);
    const __m256d finite = _mm256_and_pd(valid, _mm256_cmp_pd(_mm256_andnot_pd(sign, zd), inf, _CMP_LT_OQ));
    const __m256d inlier = _mm256_and_pd(valid, _mm256_cmp_pd(_mm256_andnot_pd(sign, dz), tol, _CMP_LE_OQ));
    const int through =
        _mm256_movemask_pd(_mm256_andnot_pd(inlier, _mm256_and_pd(finite, _mm256_cmp_pd(dz, margin, _CMP_GT_OQ))));
    const int in_mask = _mm256_movemask_pd(inlier);
    c.measured += __builtin_popcount(_mm256_movemask_pd(finite));
    const int n_in = __builtin_popcount(in_mask);
    c.inliers += n_in;
    if (pixels != nullptr) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(pixels), compress_epi32(pixel, in_mask));
      pixels += n_in;
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(a.kept_pixels + n_through), compress_epi32(pixel, through));
    _mm256_storeu_pd(a.kept_z + n_through, compress_pd(pz, through));
    n_through += __builtin_popcount(through);
  }
  // The 3x3 test of farther_around(), rows of four pixels masked to three inside the image.
  const __m128i three = _mm_set_epi32(0, -1, -1, -1);
  for (int k = 0; k < n_through; ++k) {
    const int pixel = a.kept_pixels[k], v = pixel / depth.width, u = pixel - v * depth.width;
    const double z_limit = a.kept_z[k] + a.through_margin;
    if (u > 0 && v > 0 && u + 1 < depth.width && v + 1 < depth.height) {
      const __m256d limit = _mm256_set1_pd(z_limit);
      const float* row = image + pixel - depth.width - 1;
      __m256d nearer = _mm256_setzero_pd();
      for (int dv = 0; dv < 3; ++dv, row += depth.width) {
        const __m256d zr = _mm256_cvtps_pd(_mm_maskload_ps(row, three));
        nearer = _mm256_or_pd(nearer, _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, zr), inf, _CMP_LT_OQ),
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

__attribute__((target("avx2"))) void search_keep_avx2(const SearchKeepArgs& a) {
  const auto [X, Y, Z, NX, NY, NZ] = column_pointers(a.x, a.stride);
  const __m256d r00 = _mm256_set1_pd(a.R[0]), r01 = _mm256_set1_pd(a.R[1]), r02 = _mm256_set1_pd(a.R[2]);
  const __m256d r10 = _mm256_set1_pd(a.R[3]), r11 = _mm256_set1_pd(a.R[4]), r12 = _mm256_set1_pd(a.R[5]);
  const __m256d r20 = _mm256_set1_pd(a.R[6]), r21 = _mm256_set1_pd(a.R[7]), r22 = _mm256_set1_pd(a.R[8]);
  const __m256d tx = _mm256_set1_pd(a.t[0]), ty = _mm256_set1_pd(a.t[1]), tz = _mm256_set1_pd(a.t[2]);
  const __m256d cx = _mm256_set1_pd(a.centre[0]), cy = _mm256_set1_pd(a.centre[1]), cz = _mm256_set1_pd(a.centre[2]);
  const __m256d turn = _mm256_set1_pd(a.max_turn), shift = _mm256_set1_pd(a.max_shift);
  const __m256d rounding = _mm256_set1_pd(1e-3), pi = _mm256_set1_pd(M_PI), right = _mm256_set1_pd(0.5 * M_PI);
  for (std::size_t i = 0; i < a.count; i += 8) {
    int bits = 0;
    for (std::size_t h = 0; h < 8; h += 4) {
      const std::size_t j = i + h;
      const __m256d x = _mm256_loadu_pd(X + j), y = _mm256_loadu_pd(Y + j), z = _mm256_loadu_pd(Z + j);
      const __m256d px =
          _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r00, x), _mm256_mul_pd(r01, y)), _mm256_mul_pd(r02, z)), tx);
      const __m256d py =
          _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r10, x), _mm256_mul_pd(r11, y)), _mm256_mul_pd(r12, z)), ty);
      const __m256d pz =
          _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r20, x), _mm256_mul_pd(r21, y)), _mm256_mul_pd(r22, z)), tz);
      const __m256d dist =
          _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(px, px), _mm256_mul_pd(py, py)), _mm256_mul_pd(pz, pz)));
      const __m256d ex = _mm256_sub_pd(px, cx), ey = _mm256_sub_pd(py, cy), ez = _mm256_sub_pd(pz, cz);
      const __m256d moved = _mm256_add_pd(
          _mm256_mul_pd(turn, _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey)),
                                                           _mm256_mul_pd(ez, ez)))),
          shift);
      const __m256d far = _mm256_cmp_pd(dist, moved, _CMP_GT_OQ);
      const __m256d spread = _mm256_add_pd(_mm256_add_pd(turn, _mm256_div_pd(moved, _mm256_sub_pd(dist, moved))), rounding);
      const __m256d reach = _mm256_blendv_pd(pi, spread, far);
      const __m256d na = _mm256_loadu_pd(NX + j), nb = _mm256_loadu_pd(NY + j), nc = _mm256_loadu_pd(NZ + j);
      const __m256d nx = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r00, na), _mm256_mul_pd(r01, nb)), _mm256_mul_pd(r02, nc));
      const __m256d ny = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r10, na), _mm256_mul_pd(r11, nb)), _mm256_mul_pd(r12, nc));
      const __m256d nz = _mm256_add_pd(_mm256_mul_pd(r20, na), _mm256_add_pd(_mm256_mul_pd(r21, nb), _mm256_mul_pd(r22, nc)));
      const __m256d dot = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, px), _mm256_mul_pd(ny, py)), _mm256_mul_pd(nz, pz));
      const __m256d keep =
          _mm256_or_pd(_mm256_cmp_pd(reach, right, _CMP_GE_OQ), _mm256_cmp_pd(dot, _mm256_mul_pd(reach, dist), _CMP_LT_OQ));
      bits |= _mm256_movemask_pd(keep) << h;
    }
    a.keep[i / 8] = static_cast<std::uint8_t>(bits);
  }
}

}  // namespace binpick::recognition::detail
#endif
