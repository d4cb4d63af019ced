// Philox through Random123 (and the choice of its AVX2 build), the ziggurat on single words, and
// the row outlier gaps.
#include "noise_stream.hpp"

#include "vector_build.hpp"

#include <Random123/philox.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace binpick::render_detail {

// philox_avx2.cpp
void philox_pixel_words_avx2(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n, std::uint32_t* out0,
                             std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3);

void philox_block(const NoiseKey& key, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, std::uint32_t c3,
                  std::uint32_t out[4]) {
  const r123::Philox4x32::ctr_type c = {{c0, c1, c2, c3}};
  const r123::Philox4x32::key_type k = {{key.k0, key.k1}};
  const r123::Philox4x32::ctr_type r = r123::Philox4x32()(c, k);
  for (int j = 0; j < 4; ++j) out[j] = r.v[j];
}

void philox_pixel_words_scalar(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n, std::uint32_t* out0,
                               std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3) {
  const r123::Philox4x32::key_type k = {{key.k0, key.k1}};
  const r123::Philox4x32 philox;
  for (int i = 0; i < n; ++i) {
    const r123::Philox4x32::ctr_type c = {{first + static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(domain), 0, 0}};
    const r123::Philox4x32::ctr_type r = philox(c, k);
    out0[i] = r.v[0];
    out1[i] = r.v[1];
    out2[i] = r.v[2];
    out3[i] = r.v[3];
  }
}

void philox_pixel_words(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n, std::uint32_t* out0,
                        std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (avx2_enabled()) {
    philox_pixel_words_avx2(key, domain, first, n, out0, out1, out2, out3);
    return;
  }
#endif
  philox_pixel_words_scalar(key, domain, first, n, out0, out1, out2, out3);
}

ZigguratTables::ZigguratTables() {
  constexpr double m1 = 8388608.0;  // 2^23
  double dn = kZigguratR, tn = dn;
  constexpr double vn = 4.92867323399e-3;  // the area of each layer
  const double q = vn / std::exp(-0.5 * dn * dn);
  k[0] = static_cast<std::uint32_t>((dn / q) * m1);
  k[1] = 0;
  w[0] = q / m1;
  w[kZigguratLayers - 1] = dn / m1;
  f[0] = 1.0;
  f[kZigguratLayers - 1] = std::exp(-0.5 * dn * dn);
  for (int i = kZigguratLayers - 2; i >= 1; --i) {
    dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
    k[i + 1] = static_cast<std::uint32_t>((dn / tn) * m1);
    tn = dn;
    f[i] = std::exp(-0.5 * dn * dn);
    w[i] = dn / m1;
  }
  for (int i = 0; i < kZigguratLayers; ++i) w_float[i] = static_cast<float>(w[i]);
}
const ZigguratTables kZiggurat;

namespace {

/// Further words for one normal variate whose first word was rejected.
class RetryStream {
 public:
  RetryStream(const NoiseKey& key, std::uint32_t pixel, std::uint32_t which) : key_(key), pixel_(pixel), which_(which) {}
  std::uint32_t next() {
    if (used_ == 4) {
      philox_block(key_, pixel_, static_cast<std::uint32_t>(NoiseDomain::kNormalRetry), which_, attempt_++, words_);
      used_ = 0;
    }
    return words_[used_++];
  }
  double uniform() { return uniform_open01(next()); }

 private:
  NoiseKey key_;
  std::uint32_t pixel_, which_, attempt_ = 0;
  std::uint32_t words_[4] = {0, 0, 0, 0};
  int used_ = 4;
};

}  // namespace

double ziggurat_normal_retry(std::int32_t hz, int iz, const NoiseKey& key, std::uint32_t pixel, std::uint32_t which) {
  const ZigguratTables& t = kZiggurat;
  RetryStream more(key, pixel, which);
  for (;;) {
    const double x = hz * t.w[iz];
    if (iz == 0) {  // the tail beyond r
      constexpr double r = kZigguratR;
      double a = 0, b = 0;
      do {
        a = -std::log(more.uniform()) / r;
        b = -std::log(more.uniform());
      } while (b + b < a * a);
      return hz > 0 ? r + a : -r - a;
    }
    if (t.f[iz] + more.uniform() * (t.f[iz - 1] - t.f[iz]) < std::exp(-0.5 * x * x)) return x;
    const std::uint32_t w = more.next();
    hz = static_cast<std::int32_t>(w) >> 8;
    iz = static_cast<int>(w & 255u);
    if (static_cast<std::uint32_t>(std::abs(hz)) < t.k[iz]) return hz * t.w[iz];
  }
}

RowOutliers::RowOutliers(const NoiseKey& key, std::uint32_t row, double rate)
    : key_(key), row_(row), log_keep_(rate < 1.0 ? std::log1p(-rate) : 0.0) {
  next_ = rate > 0.0 ? gap() : std::numeric_limits<long>::max();
}

std::uint32_t RowOutliers::word() {
  if (used_ == 4) {
    philox_block(key_, row_, static_cast<std::uint32_t>(NoiseDomain::kOutlierRow), counter_++, 0, words_);
    used_ = 0;
  }
  return words_[used_++];
}

// Pixels skipped before the next outlier: floor(log(1 - u) / log(1 - rate)) for u uniform in [0, 1)
// with 53 bits (a 32-bit u would round small rates).
long RowOutliers::gap() {
  if (log_keep_ == 0.0) return 0;
  const std::uint64_t hi = word() >> 5, lo = word() >> 6;
  const double u = static_cast<double>((hi << 26) | lo) * 0x1.0p-53;
  const double k = std::floor(std::log1p(-u) / log_keep_);
  return k > 1e15 ? static_cast<long>(1e15) : static_cast<long>(k);
}

double RowOutliers::take_bias() {
  const double b = 0.5 + uniform_open01(word());
  next_ += 1 + gap();
  return b;
}

}  // namespace binpick::render_detail
