#include "common/byte_size.h"

#include <gmock/gmock.h>

#include "common/error.h"

namespace motif {
namespace {
using ::testing::HasSubstr;

TEST(ByteSize, ReadsDecimalAndBinaryUnits) {
  EXPECT_EQ(parse_byte_size("5GB", "--shard-size"), 5'000'000'000ULL);
  EXPECT_EQ(parse_byte_size("64kb", "--shard-size"), 64'000ULL);
  EXPECT_EQ(parse_byte_size("2GiB", "--shard-size"), 2ULL << 30);
  EXPECT_EQ(parse_byte_size("123", "--shard-size"), 123ULL);
  for (const char* bad : {"", "GB", "0", "5 GB", "5XB", "-1GB", "99999999999999999999GB"}) {
    try {
      parse_byte_size(bad, "--shard-size");
      ADD_FAILURE() << bad;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr("--shard-size")) << bad;
    }
  }
  EXPECT_EQ(format_byte_size(13'486'927'872ULL), "13.49 GB");
}

}  // namespace
}  // namespace motif
