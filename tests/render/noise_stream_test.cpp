// The keyed noise streams: Philox against Random123's published answers, its AVX2 build against the
// portable one word for word, ziggurat normals and outlier gaps against their distributions with a
// Kolmogorov-Smirnov test at significance 0.001.
#include "../../render/src/noise_stream.hpp"

#include "../../render/src/vector_build.hpp"
#include "render_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace binpick::render_detail {
namespace {

TEST(NoiseStream, PhiloxGivesRandom123sKnownAnswers) {
  // Random123's tests/kat_vectors, the three philox4x32 10 lines: counter, key, output.
  struct Kat {
    std::uint32_t c[4], k[2], out[4];
  };
  const Kat kats[] = {
      {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
       {0xffffffff, 0xffffffff},
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
       {0xa4093822, 0x299f31d0},
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const Kat& kat : kats) {
    std::uint32_t out[4];
    philox_block(NoiseKey{kat.k[0], kat.k[1]}, kat.c[0], kat.c[1], kat.c[2], kat.c[3], out);
    for (int j = 0; j < 4; ++j) EXPECT_EQ(out[j], kat.out[j]) << "word " << j;
  }
}

TEST(NoiseStream, PixelWordsAreThoseOfEachCounterInEveryBuild) {
  const NoiseKey key{0x12345678u, 0x9abcdef0u};
  for (const int n : {1, 7, 8, 13, 640}) {
    for (const std::uint32_t first : {0u, 1000u, 0xfffffffcu}) {  // the last wraps around 2^32
      std::vector<std::uint32_t> fast(4 * n), portable(4 * n);
      philox_pixel_words(key, NoiseDomain::kPixel, first, n, &fast[0], &fast[n], &fast[2 * n], &fast[3 * n]);
      {
        ScopedPortableVectors sse2;
        philox_pixel_words(key, NoiseDomain::kPixel, first, n, &portable[0], &portable[n], &portable[2 * n], &portable[3 * n]);
      }
      EXPECT_EQ(fast, portable) << "n " << n << ", first " << first;
      for (int i = 0; i < n; i += 5) {
        std::uint32_t out[4];
        philox_block(key, first + static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(NoiseDomain::kPixel), 0, 0, out);
        for (int j = 0; j < 4; ++j)
          ASSERT_EQ(fast[static_cast<std::size_t>(j * n + i)], out[j]) << "pixel " << i << " word " << j;
      }
    }
  }
  // Another domain or key gives other words.
  std::uint32_t a[4], b[4], c[4];
  philox_block(key, 5, static_cast<std::uint32_t>(NoiseDomain::kPixel), 0, 0, a);
  philox_block(key, 5, static_cast<std::uint32_t>(NoiseDomain::kOutlierRow), 0, 0, b);
  philox_block(NoiseKey{key.k0 + 1, key.k1}, 5, static_cast<std::uint32_t>(NoiseDomain::kPixel), 0, 0, c);
  EXPECT_NE(a[0], b[0]);
  EXPECT_NE(a[0], c[0]);
}

TEST(NoiseStream, ZigguratNormalsAreStandardNormal) {
  // 10^6 variates from the pixel words of one key: KS against Φ at significance 0.001, the first
  // two moments within 5 standard errors, and the tail beyond r (its own code path) as often as Φ says.
  const NoiseKey key{2024u, 7u};
  constexpr int kRow = 1000, kRows = 1000;
  std::vector<std::uint32_t> w0(kRow), w1(kRow), w2(kRow), w3(kRow);
  std::vector<double> x;
  x.reserve(static_cast<std::size_t>(kRow) * kRows);
  std::size_t tail = 0;
  for (int r = 0; r < kRows; ++r) {
    const std::uint32_t first = static_cast<std::uint32_t>(r * kRow);
    philox_pixel_words(key, NoiseDomain::kPixel, first, kRow, w0.data(), w1.data(), w2.data(), w3.data());
    for (int i = 0; i < kRow; ++i) {
      const double z = ziggurat_normal(w0[static_cast<std::size_t>(i)], key, first + static_cast<std::uint32_t>(i), 0);
      tail += std::abs(z) > kZigguratR ? 1 : 0;
      x.push_back(z);
    }
  }
  const double n = static_cast<double>(x.size());
  double mean = 0, var = 0;
  for (const double v : x) mean += v / n;
  for (const double v : x) var += (v - mean) * (v - mean) / n;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
  const double p_tail = 2.0 * test::normal_cdf(-kZigguratR);  // 2.6e-4
  EXPECT_NEAR(static_cast<double>(tail), n * p_tail, 5.0 * std::sqrt(n * p_tail));
  const double d = test::ks_statistic(x, test::normal_cdf);
  EXPECT_LT(d, test::ks_critical_001(x.size())) << "KS D = " << d << " over " << x.size() << " variates";
}

TEST(NoiseStream, RetriedVariatesDependOnlyOnTheirPixel) {
  // A word outside its layer's rectangle continues on its pixel's own retry stream: the same
  // (key, pixel, which) always gives the same variate; another pixel or `which` often another.
  const NoiseKey key{99u, 1u};
  int rejected = 0, other_pixel = 0, other_which = 0;
  for (std::uint32_t i = 0; rejected < 500; ++i) {
    const std::uint32_t word = i * 2654435761u;
    const std::int32_t hz = static_cast<std::int32_t>(word) >> 8;
    if (static_cast<std::uint32_t>(std::abs(hz)) < kZiggurat.k[word & 255u]) continue;
    ++rejected;
    const double a = ziggurat_normal(word, key, 10, 0);
    ASSERT_TRUE(std::isfinite(a));
    ASSERT_EQ(a, ziggurat_normal(word, key, 10, 0));
    other_pixel += a != ziggurat_normal(word, key, 11, 0) ? 1 : 0;
    other_which += a != ziggurat_normal(word, key, 10, 1) ? 1 : 0;
  }
  EXPECT_GT(other_pixel, 50);
  EXPECT_GT(other_which, 50);
}

TEST(NoiseStream, RowOutliersAreIndependentPerPixelWithTheRate) {
  const NoiseKey key{5u, 6u};
  for (const double rate : {0.001, 0.05}) {
    constexpr long kWidth = 640;
    constexpr std::uint32_t kRows = 4000;
    std::size_t marked = 0;
    std::vector<double> biases;
    std::vector<std::size_t> per_column(kWidth, 0);
    for (std::uint32_t row = 0; row < kRows; ++row) {
      RowOutliers o(key, row, rate);
      long last = -1;
      while (o.next_column() < kWidth) {
        const long u = o.next_column();
        ASSERT_GT(u, last);
        last = u;
        ++marked;
        ++per_column[static_cast<std::size_t>(u)];
        biases.push_back(o.take_bias());
      }
    }
    const double n = static_cast<double>(kWidth) * kRows;
    EXPECT_NEAR(static_cast<double>(marked), n * rate, 5.0 * std::sqrt(n * rate * (1 - rate))) << "rate " << rate;
    // Not bunched at the start of rows: the first and second half of the columns get the same share.
    std::size_t left = 0;
    for (long u = 0; u < kWidth / 2; ++u) left += per_column[static_cast<std::size_t>(u)];
    EXPECT_NEAR(static_cast<double>(left), 0.5 * marked, 5.0 * std::sqrt(0.25 * marked)) << "rate " << rate;
    const double d = test::ks_statistic(biases, [](double b) { return std::clamp(b - 0.5, 0.0, 1.0); });
    EXPECT_LT(d, test::ks_critical_001(biases.size())) << "bias U(0.5, 1.5), rate " << rate;
  }
  RowOutliers none(key, 0, 0.0);
  EXPECT_GE(none.next_column(), 1L << 40);
  RowOutliers all(key, 0, 1.0);
  for (long u = 0; u < 10; ++u) {
    ASSERT_EQ(all.next_column(), u);
    (void)all.take_bias();
  }
}

TEST(NoiseStream, UniformsFromWordsAreInsideTheOpenInterval) {
  EXPECT_GT(uniform_open01(0u), 0.0);
  EXPECT_LT(uniform_open01(0xffffffffu), 1.0);
  EXPECT_DOUBLE_EQ(uniform_open01(0x80000000u), 0.5 + 0.5 * 0x1.0p-32);
}

}  // namespace
}  // namespace binpick::render_detail
