// Private to render/: the sensor model's random draws as keyed, counter-based streams (Random123's
// Philox4x32-10), so every pixel's noise is a function of (frame key, pixel) alone: rows and pixels
// can be computed in any order, in any number of threads, or several at once in vector lanes.
#pragma once

#include <cstdint>

namespace binpick::render_detail {

/// The frame's key: one 64-bit draw of the caller's generator.
struct NoiseKey {
  std::uint32_t k0 = 0, k1 = 0;
};

/// What a counter's second word says the draw is for; the first word is the pixel or the row.
enum class NoiseDomain : std::uint32_t { kPixel = 0, kOutlierRow = 1, kNormalRetry = 2 };

/// Philox4x32-10 of counter (c0, c1, c2, c3) under `key` (Random123's r123::Philox4x32).
void philox_block(const NoiseKey& key, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, std::uint32_t c3,
                  std::uint32_t out[4]);

/// The four words of counters (first + i, domain, 0, 0) for i in [0, n): word j of pixel i in
/// out_j[i]. An AVX2 build runs where avx2_enabled(); the words are the same bit for bit.
void philox_pixel_words(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n, std::uint32_t* out0,
                        std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3);
/// The portable build of philox_pixel_words (for tests that compare the two).
void philox_pixel_words_scalar(const NoiseKey& key, NoiseDomain domain, std::uint32_t first, int n, std::uint32_t* out0,
                               std::uint32_t* out1, std::uint32_t* out2, std::uint32_t* out3);

/// A uniform in (0, 1) from one word: (w + 1/2)·2^-32.
inline double uniform_open01(std::uint32_t w) { return (static_cast<double>(w) + 0.5) * 0x1.0p-32; }

/// Ziggurat tables (Marsaglia & Tsang 2000) of 256 layers, for 23-bit abscissae with a sign: 99.3 %
/// of words fall inside a layer's rectangle.
inline constexpr int kZigguratLayers = 256;
inline constexpr double kZigguratR = 3.6541528853610088;  // where the tail begins
struct ZigguratTables {
  std::uint32_t k[kZigguratLayers];
  double w[kZigguratLayers];
  double f[kZigguratLayers];
  float w_float[kZigguratLayers];  ///< w rounded to float, for the vector lanes
  ZigguratTables();
};
extern const ZigguratTables kZiggurat;

/// The rejected case of ziggurat_normal, from the first word's layer and abscissa.
double ziggurat_normal_retry(std::int32_t hz, int iz, const NoiseKey& key, std::uint32_t pixel, std::uint32_t which);

/// A standard normal variate by the ziggurat method on one 32-bit word: 8 bits pick the layer and
/// the other 24 give the signed abscissa, so the two are independent. 99.3 % of words are
/// accepted at once (a multiply); a rejected one continues on the retry stream of (pixel, which):
/// counters (pixel, kNormalRetry, which, attempt).
inline double ziggurat_normal(std::uint32_t word, const NoiseKey& key, std::uint32_t pixel, std::uint32_t which) {
  const std::int32_t hz = static_cast<std::int32_t>(word) >> 8;  // arithmetic shift: [-2^23, 2^23)
  const int iz = static_cast<int>(word & 255u);
  const std::uint32_t mag = hz < 0 ? static_cast<std::uint32_t>(-hz) : static_cast<std::uint32_t>(hz);
  if (mag < kZiggurat.k[iz]) return hz * kZiggurat.w[iz];
  return ziggurat_normal_retry(hz, iz, key, pixel, which);
}

/// The outliers of one image row: positions where the next pixel is moved away, as gaps of a
/// geometric distribution (per-pixel probability `rate`) drawn from counters (row, kOutlierRow, k, 0).
class RowOutliers {
 public:
  RowOutliers(const NoiseKey& key, std::uint32_t row, double rate);
  /// The column of the next outlier at or after the current one (>= width means none left in the row).
  [[nodiscard]] long next_column() const { return next_; }
  /// The bias factor U(0.5, 1.5) of the outlier at next_column(); then moves on to the one after it.
  double take_bias();

 private:
  std::uint32_t word();
  long gap();
  NoiseKey key_;
  std::uint32_t row_;
  double log_keep_;  // log(1 - rate); 0 when every pixel is an outlier
  std::uint32_t counter_ = 0;
  std::uint32_t words_[4] = {0, 0, 0, 0};
  int used_ = 4;
  long next_ = 0;
};

}  // namespace binpick::render_detail
