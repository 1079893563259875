// Every fuzz target (tests/fuzz/targets) over its seed corpus and the regression inputs kept from
// fuzzing (tests/fuzz/corpus/<target>/): each input must end cleanly — parsed, or refused with a
// motif::Error. scripts/fuzz.sh runs the same targets under libFuzzer with ASan and UBSan.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_target.h"

namespace motif::fuzz {
namespace {
namespace fs = std::filesystem;

TEST(FuzzSeeds, EveryTargetAcceptsOrRefusesEachOfItsInputsCleanly) {
  ASSERT_GE(targets().size(), 7u);
  for (const auto& [name, target] : targets()) {
    const fs::path corpus = fs::path(MOTIF_FUZZ_CORPUS_DIR) / name;
    ASSERT_TRUE(fs::is_directory(corpus)) << "no seed corpus for " << name << " in " << corpus;
    int inputs = 0;
    for (const auto& e : fs::directory_iterator(corpus)) {
      std::ifstream in(e.path(), std::ios::binary);
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      SCOPED_TRACE(e.path().string());
      EXPECT_EQ(target(bytes.data(), bytes.size()), 0);
      ++inputs;
    }
    EXPECT_GE(inputs, 2) << name << ": a seed and at least one malformed input";
  }
}

}  // namespace
}  // namespace motif::fuzz
