#include "common/hashing.h"

#include <gtest/gtest.h>

namespace motif {
namespace {

// Reference values of the published algorithms (splitmix64's first outputs from state 0, FNV-1a's
// test vectors): a change here changes every seeded split, subset and cache key.
TEST(Hashing, Splitmix64MatchesTheReferenceGenerator) {
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64(0x9e3779b97f4a7c15ULL), 0x6e789e6aa1b965f4ULL);
}

TEST(Hashing, Fnv1a64MatchesTheTestVectors) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
}

TEST(Hashing, Hex64IsSixteenLowercaseDigits) {
  EXPECT_EQ(hex64(0xabcULL), "0000000000000abc");
  EXPECT_EQ(hex64(0xffffffffffffffffULL), "ffffffffffffffff");
}

}  // namespace
}  // namespace motif
