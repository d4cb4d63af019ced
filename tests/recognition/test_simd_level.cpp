#include "../../recognition/src/simd_level.hpp"

#include "binpick/core/error.hpp"

#include <gtest/gtest.h>

#include <string>

namespace binpick::recognition::detail {
namespace {

TEST(SimdLevel, CapLowersTheLevelAndScopeRestoresIt) {
  const SimdLevel offered = simd_level();
  {
    ScopedSimdCap portable(SimdLevel::kSse2);
    EXPECT_EQ(simd_level(), SimdLevel::kSse2);
    {
      ScopedSimdCap wide(SimdLevel::kAvx512);
      EXPECT_EQ(simd_level(), offered);  // lifting the cap never exceeds what the CPU offers
    }
    EXPECT_EQ(simd_level(), SimdLevel::kSse2);
  }
  EXPECT_EQ(simd_level(), offered);
}

TEST(SimdLevel, CapAtAvx2NeverGivesAvx512) {
  ScopedSimdCap cap(SimdLevel::kAvx2);
  EXPECT_NE(simd_level(), SimdLevel::kAvx512);
}

TEST(SimdLevel, EnvironmentValuesAndABadOne) {
  EXPECT_EQ(parse_simd_cap(nullptr), SimdLevel::kAvx512);
  EXPECT_EQ(parse_simd_cap(""), SimdLevel::kAvx512);
  EXPECT_EQ(parse_simd_cap("sse2"), SimdLevel::kSse2);
  EXPECT_EQ(parse_simd_cap("avx2"), SimdLevel::kAvx2);
  EXPECT_EQ(parse_simd_cap("avx512"), SimdLevel::kAvx512);
  try {
    parse_simd_cap("AVX");
    FAIL() << "no error for an unknown value";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("BINPICK_SIMD"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'AVX'"), std::string::npos);
  }
}

}  // namespace
}  // namespace binpick::recognition::detail
