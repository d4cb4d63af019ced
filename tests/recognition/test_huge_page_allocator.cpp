// The allocator of feature extraction's full-image buffers: large buffers are 2 MiB aligned (so
// the kernel can back them with huge pages), small ones are ordinary, contents survive growth.
#include "../../recognition/src/huge_page_allocator.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace binpick::recognition::detail {
namespace {

using Buffer = std::vector<int, HugePageAllocator<int>>;

TEST(HugePageAllocator, LargeBuffersAreHugePageAligned) {
  Buffer b(640 * 480, -1);  // a label image: 1.2 MB
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.data()) % HugePageAllocator<int>::kHugePage, 0u);
  EXPECT_EQ(b.front(), -1);
  EXPECT_EQ(b.back(), -1);
}

TEST(HugePageAllocator, GrowthFromSmallToLargeKeepsTheContents) {
  Buffer b;
  for (int i = 0; i < 400000; ++i) b.push_back(i);  // crosses the small/large threshold while growing
  ASSERT_EQ(b.size(), 400000u);
  for (int i = 0; i < 400000; i += 997) ASSERT_EQ(b[static_cast<std::size_t>(i)], i);
  b.clear();
  b.shrink_to_fit();
  b.assign(10, 7);  // small again: an ordinary allocation
  EXPECT_EQ(b[9], 7);
}

TEST(HugePageAllocator, ImpossibleSizeThrowsBadAlloc) {
  HugePageAllocator<int> a;
  EXPECT_THROW((void)a.allocate(std::numeric_limits<std::size_t>::max() / 2), std::bad_alloc);
}

}  // namespace
}  // namespace binpick::recognition::detail
