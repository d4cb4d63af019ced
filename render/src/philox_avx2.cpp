// Philox4x32-10 on eight counters at once (AVX2): the same words as Random123's scalar
// r123::Philox4x32, bit for bit (integer arithmetic only). Every function carries target("avx2").
#include "noise_stream.hpp"

#include <Random123/philox.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

namespace binpick::render_detail {
namespace {

#define BINPICK_AVX2 __attribute__((target("avx2")))

// (hi, lo) of m * x per 32-bit lane: _mm256_mul_epu32 multiplies the even lanes, so the odd lanes
// are shifted down and multiplied apart, and the halves are blended back.
BINPICK_AVX2 inline void mulhilo(__m256i m, __m256i x, __m256i& hi, __m256i& lo) {
  const __m256i even = _mm256_mul_epu32(x, m);
  const __m256i odd = _mm256_mul_epu32(_mm256_srli_epi64(x, 32), m);
  lo = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0xAA);
  hi = _mm256_blend_epi32(_mm256_srli_epi64(even, 32), odd, 0xAA);
}

}  // namespace

BINPICK_AVX2 void philox_pixel_words_avx2(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n,
                                          std::uint32_t* out0, std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3) {
  const __m256i m0 = _mm256_set1_epi32(static_cast<int>(PHILOX_M4x32_0));
  const __m256i m1 = _mm256_set1_epi32(static_cast<int>(PHILOX_M4x32_1));
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256i x0 = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first + static_cast<std::uint32_t>(i))), lane);
    __m256i x1 = _mm256_set1_epi32(static_cast<int>(domain));
    __m256i x2 = _mm256_setzero_si256();
    __m256i x3 = _mm256_setzero_si256();
    std::uint32_t k0 = key.k0, k1 = key.k1;
    for (int round = 0; round < 10; ++round) {
      __m256i hi0, lo0, hi1, lo1;
      mulhilo(m0, x0, hi0, lo0);
      mulhilo(m1, x2, hi1, lo1);
      const __m256i y0 = _mm256_xor_si256(_mm256_xor_si256(hi1, x1), _mm256_set1_epi32(static_cast<int>(k0)));
      const __m256i y2 = _mm256_xor_si256(_mm256_xor_si256(hi0, x3), _mm256_set1_epi32(static_cast<int>(k1)));
      x0 = y0;
      x1 = lo1;
      x2 = y2;
      x3 = lo0;
      k0 += PHILOX_W32_0;
      k1 += PHILOX_W32_1;
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out0 + i), x0);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out1 + i), x1);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out2 + i), x2);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out3 + i), x3);
  }
  if (i < n)
    philox_pixel_words_scalar(key, domain, first + static_cast<std::uint32_t>(i), n - i, out0 + i, out1 + i, out2 + i, out3 + i);
}

}  // namespace binpick::render_detail
#endif
