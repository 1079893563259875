// `cmake --install build --prefix P` gives a motif that works from any directory: P/bin/motif
// finds its SentencePiece shim in P/lib/motif and its configs, presets and demo tokenizer in
// P/share/motif/configs, not in the source tree or the working directory.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <filesystem>

#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;

TEST(Install, InstalledBinaryTrainsFromAnotherDirectoryWithItsShippedConfigs) {
  const auto shards = test::SynthShards::path();
  ASSERT_FALSE(shards.empty());
  const auto dir = test::temp_dir("install");
  const auto prefix = dir + "/prefix";
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("cmake --install {} --prefix {}", test::build_dir(), prefix), &log), 0)
      << log;
  EXPECT_TRUE(fs::exists(prefix + "/bin/motif"));
  EXPECT_TRUE(fs::exists(prefix + "/lib/motif/libmotif_spm_shim.so"));
  EXPECT_TRUE(fs::exists(prefix + "/share/motif/configs/tiny.yaml"));
  EXPECT_TRUE(fs::exists(prefix + "/share/motif/configs/models/tiny.yaml"));
  EXPECT_TRUE(fs::exists(prefix + "/share/motif/configs/tokenizers/tiny-512.model"));

  // From a folder with no configs/: configs/tiny.yaml, its `preset: tiny` and its tokenizer come
  // from the installation.
  const auto work = dir + "/elsewhere";
  fs::create_directories(work);
  ASSERT_FALSE(fs::exists(work + "/configs"));
  const auto cmd = fmt::format(
      "cd {} && env -u MOTIF_SPM_SHIM {}/bin/motif train --config configs/tiny.yaml --set data.shards={} "
      "--set train.max_steps=2 --set train.log_every=1 --set checkpoint.every_steps=0 --out run",
      work, prefix, shards);
  ASSERT_EQ(test::run_command(cmd, &log), 0) << log;
  EXPECT_TRUE(fs::exists(work + "/run/adapter/adapter_config.json")) << log;
  EXPECT_THAT(log, ::testing::HasSubstr("step 2/2"));

  // A config that exists nowhere is still an error naming the path.
  EXPECT_NE(test::run_command(fmt::format("cd {} && {}/bin/motif train --config configs/no-such.yaml --out run2",
                                          work, prefix),
                              &log),
            0);
  EXPECT_THAT(log, ::testing::HasSubstr("configs/no-such.yaml"));
}

}  // namespace
}  // namespace motif
