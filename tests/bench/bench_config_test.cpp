// Bench configs (configs/bench/*.yaml): a run config plus the `bench:` mapping, read by
// load_bench_config; the run part is what `motif train` would read, the bench part strict too.
#include <gmock/gmock.h>

#include <filesystem>
#include <fstream>

#include "bench/bench_config.h"
#include "common/error.h"
#include "tests/support/test_support.h"

namespace motif::bench {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string error_of(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_bench_config(path, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// (Every shipped bench config loading is tests/configs/shipped_configs_test.cpp's job.)
TEST(BenchConfig, OverridesReachTheBenchPartAndTheRunPartIsARunConfig) {
  const auto path = test::repo_root() + "/configs/bench/medium-336.yaml";
  const auto medium = load_bench_config(path, {"bench.steps=3"});
  EXPECT_EQ(medium.bench.steps, 3);
  EXPECT_EQ(medium.bench.group, 11);
  EXPECT_EQ(medium.run.source_file, path);
  // The same file as a run config: its bench mapping is not the run's business.
  EXPECT_NO_THROW(train::load_train_config(path));
}

TEST(BenchConfig, BenchKeysAreStrict) {
  const auto dir = test::temp_dir("bench_config");
  const auto path = dir + "/b.yaml";
  std::ofstream(path) << "model: {preset: tiny}\ntokenizer: configs/tokenizers/tiny-512.model\n"
                         "bench:\n  groups: 2\n  stepz: 3\n";
  EXPECT_THAT(error_of(path), HasSubstr(path + ":5:3: bench.stepz: unknown key"));
  std::ofstream(path) << "model: {preset: tiny}\ntokenizer: configs/tokenizers/tiny-512.model\nbench: {groups: 2}\n";
  EXPECT_EQ(error_of(path), "");
  EXPECT_THAT(error_of(path, {"bench.steps=0"}), HasSubstr("bench.steps"));
  EXPECT_THAT(error_of(path, {"bench.groups=two"}), HasSubstr("bench.groups: expected an integer"));
  EXPECT_THAT(error_of(path, {"train.loss=both"}), HasSubstr("train.loss: expected answer or llava, got \"both\""));
}

}  // namespace
}  // namespace motif::bench
