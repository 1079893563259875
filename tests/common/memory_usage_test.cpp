#include "common/memory_usage.h"

#include <gmock/gmock.h>

#include <cstring>
#include <memory>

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

}  // namespace
}  // namespace motif
