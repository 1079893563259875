#include "common/memory_usage.h"

#include <gmock/gmock.h>

#include <cstring>
#include <memory>

#include "common/allocator.h"

namespace motif {
namespace {

TEST(MemoryUsage, CountsTouchedHeapPagesAndThePeak) {
  const auto before = memory_usage();
  ASSERT_GT(before.resident_kib, 0);
  EXPECT_GE(before.peak_kib, before.resident_kib);
  EXPECT_GT(before.anonymous_kib + before.file_kib, 0);
  constexpr size_t kBytes = 64 << 20;
  auto block = std::make_unique<char[]>(kBytes);
  std::memset(block.get(), 1, kBytes);  // resident only once touched
  const auto after = memory_usage();
  EXPECT_GT(after.anonymous_kib - before.anonymous_kib, 60 << 10);
  EXPECT_GE(after.peak_kib, after.resident_kib);
  EXPECT_EQ(block[kBytes - 1], 1);
}

TEST(MemoryUsage, FormatsGiBWithHeapAndMapped) {
  const MemoryUsage u{3 * 1024 * 1024, 1024 * 1024, 2 * 1024 * 1024, 4 * 1024 * 1024};
  EXPECT_EQ(format_memory(u), "RSS 3.00 GiB (heap 1.00 + mapped 2.00), peak 4.00 GiB");
}

// The allocator's free pool goes back only when it is at least the asked size (a small model's
// step keeps its pages).
TEST(Allocator, ReleasesOnlyAFreePoolOfTheAskedSize) {
  EXPECT_FALSE(release_free_memory(allocator_free_bytes() + (size_t{1} << 40)));
  EXPECT_TRUE(release_free_memory(0));
}

}  // namespace
}  // namespace motif
