#include "../../recognition/src/simd_level.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace binpick::recognition::detail
