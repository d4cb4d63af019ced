// The orientation accumulator: parametrization, cells, memory.
#include "../../recognition/src/hough.hpp"

#include "binpick/core/error.hpp"
#include "test_recognize_fixtures.hpp"

#include <gtest/gtest.h>

namespace binpick::recognition {
namespace {

using namespace testing;

TEST(HoughSpace, TenDegreeBinsGive36CellsPerAxis) {
  const HoughSpace h(10.0 * M_PI / 180.0);
  EXPECT_EQ(h.cells_per_axis(), 36);
  EXPECT_EQ(h.dense_bytes(), 36u * 36u * 36u * 4u);
  EXPECT_EQ(h.bytes(), h.cells().bucket_count() * sizeof(void*));
}

TEST(HoughSpace, CellCentreIsWithinHalfABinOfTheRotationVector) {
  HoughSpace h(0.1745);
  Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d R = random_rotation(rng);
    const Eigen::AngleAxisd aa(R);
    const Eigen::Vector3d r = aa.angle() * aa.axis();
    const auto c = h.cell_of(R);
    EXPECT_LE((h.cell_center(c) - r).cwiseAbs().maxCoeff(), 0.5 * 0.1745 + 1e-9);
    EXPECT_EQ(h.cell(h.key(c)), c);
    h.add(R, i);
  }
  std::size_t total = 0;
  for (const auto& [k, ids] : h.cells()) total += ids.size();
  EXPECT_EQ(total, 100u);
  EXPECT_LT(h.bytes(), h.dense_bytes());
}

TEST(HoughSpace, RejectsABadBinSize) {
  EXPECT_THROW(HoughSpace(0.0), InputError);
  EXPECT_THROW(HoughSpace(-1.0), InputError);
  EXPECT_THROW(HoughSpace(std::nan("")), InputError);
}

}  // namespace
}  // namespace binpick::recognition
