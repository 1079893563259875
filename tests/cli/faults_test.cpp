// Faults against the built binary (docs/outputs.md): every writing command on a full disk — a
// file-size limit (RLIMIT_FSIZE, `ulimit -f`) with SIGXFSZ ignored, so writes fail with EFBIG as
// on a full filesystem — ends with one clean error line and exit 1 or 2, never a signal; the output
// it would have replaced is intact byte for byte, no temporary file is left beside it, and the same
// command succeeds once there is room.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Faults : ::testing::Test {
  static std::string dir;
  static std::string m;  // motif --threads 1

  static void SetUpTestSuite() {
    dir = test::temp_dir("faults");
    m = test::motif_binary() + " --threads 1";
    const auto tokenizer = test::fixture("hf-tiny/tokenizer/tokenizer.model");
    for (const auto& cmd : {
             fmt::format("{} synth --out {}/synth --human 3 --robot 3 --seed 2 --frames 8 --frame-size 64", m, dir),
             fmt::format("{1} build-shards --manifest {0}/synth/manifest.json --root {0}/synth --out {0}/shards "
                         "--negatives 2 --image-size 28", dir, m),
             fmt::format("{} train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={}/shards "
                         "--set train.max_steps=2 --set eval.enabled=false --out {}/run",
                         m, test::repo_root(), tokenizer, dir, dir),
         }) {
      std::string log;
      ASSERT_EQ(test::run_command(cmd, &log), 0) << cmd << "\n" << log;
    }
  }

  // `command` writes `output`: made once with room, then again on a disk that is full after
  // `blocks` 512-byte blocks; the second must fail cleanly and leave the first's output as it was.
  static void expect_clean_failure_on_full_disk(const std::string& command, const std::string& output,
                                                int blocks = 2) {
    std::string log;
    ASSERT_EQ(test::run_command(command, &log), 0) << command << "\n" << log;
    const auto before = test::snapshot(output);
    ASSERT_FALSE(before.empty()) << output;
    const int code = test::run_command(fmt::format("ulimit -f {}; trap '' XFSZ; {}", blocks, command), &log);
    EXPECT_TRUE(code == 1 || code == 2) << "exit " << code << " (a signal is 128+N) for " << command << "\n" << log;
    EXPECT_THAT(log, HasSubstr("error: ")) << command;
    EXPECT_THAT(log, ::testing::Not(HasSubstr("Exception raised from"))) << "a backtrace:\n" << log;
    EXPECT_TRUE(test::snapshot(output) == before) << output << " changed after a failed write by " << command;
    EXPECT_TRUE(test::write_leftovers(output).empty()) << fmt::format("{}", fmt::join(test::write_leftovers(output), ", "));
    ASSERT_EQ(test::run_command(command, &log), 0) << "the rerun with room failed: " << command << "\n" << log;
  }
};
std::string Faults::dir;
std::string Faults::m;

TEST_F(Faults, SynthOnAFullDisk) {
  expect_clean_failure_on_full_disk(
      fmt::format("{} synth --out {}/synth2 --human 2 --robot 2 --seed 5 --frames 8 --frame-size 64", m, dir),
      dir + "/synth2");
}

TEST_F(Faults, BuildShardsOnAFullDisk) {
  for (const int blocks : {1, 8, 30}) {  // inside the first shard, later shards, the index
    expect_clean_failure_on_full_disk(
        fmt::format("{1} build-shards --manifest {0}/synth/manifest.json --root {0}/synth --out {0}/shards2 "
                    "--negatives 2 --image-size 28 --demos-per-shard 2", dir, m),
        dir + "/shards2", blocks);
  }
}

TEST_F(Faults, ConvertAndMergeOnAFullDisk) {
  expect_clean_failure_on_full_disk(
      fmt::format("{} convert --in {} --out {}/ckpt --dtype f32", m, test::fixture("hf-tiny"), dir), dir + "/ckpt", 40);
  expect_clean_failure_on_full_disk(fmt::format("{} merge --model {}/ckpt --adapter {}/run/adapter --out {}/merged",
                                                m, dir, dir, dir),
                                    dir + "/merged", 40);
}

TEST_F(Faults, FileOutputsOnAFullDisk) {
  const auto frame = dir + "/synth/demos/" + fs::directory_iterator(dir + "/synth/demos")->path().filename().string() +
                     "/last.png";
  expect_clean_failure_on_full_disk(fmt::format("{} preprocess --image {} --size 336 --out {}/pixels.safetensors", m,
                                                frame, dir),
                                    dir + "/pixels.safetensors");
  expect_clean_failure_on_full_disk(fmt::format("{} forward --model {} --inputs {} --out {}/forward.safetensors", m,
                                                test::fixture("hf-tiny"), test::fixture("hf-tiny/inputs.safetensors"), dir),
                                    dir + "/forward.safetensors");
  expect_clean_failure_on_full_disk(fmt::format("{} rank --run {}/run --task 'shake the bottle' --motion 'move up and "
                                                "down' --demos {}/synth/demos --out {}/ranking.csv", m, dir, dir, dir),
                                    dir + "/ranking.csv", 0);
}

TEST_F(Faults, CacheFeaturesOnAFullDisk) {
  fs::copy(dir + "/shards", dir + "/shards-cache", fs::copy_options::recursive);
  expect_clean_failure_on_full_disk(fmt::format("{} cache-features --shards {}/shards-cache --run {}/run --force", m, dir,
                                                dir),
                                    dir + "/shards-cache", 4);
}

TEST_F(Faults, EvalReportOnAFullDisk) {
  expect_clean_failure_on_full_disk(fmt::format("{} eval --run {}/run --shards {}/shards --split train --out {}/report",
                                                m, dir, dir, dir),
                                    dir + "/report", 0);
}

// A full disk during training: a clean error, and once there is room the same command starts the
// run (the disk filled before its config.yaml was written) or --resume continues it (later).
TEST_F(Faults, TrainOnAFullDiskResumesOnceThereIsRoom) {
  const auto run = dir + "/run-full";
  const auto train = fmt::format("{} train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={}/shards "
                                 "--set train.max_steps=4 --set checkpoint.every_steps=2 --set eval.enabled=false --out {}",
                                 m, test::repo_root(), test::fixture("hf-tiny/tokenizer/tokenizer.model"), dir, run);
  for (const int blocks : {2, 200}) {  // the first checkpoint's tensors; its optimizer state
    fs::remove_all(run);
    std::string log;
    const int code = test::run_command(fmt::format("ulimit -f {}; trap '' XFSZ; {}", blocks, train), &log);
    EXPECT_TRUE(code == 1 || code == 2) << "exit " << code << "\n" << log;
    EXPECT_THAT(log, HasSubstr("error: "));
    EXPECT_THAT(log, ::testing::Not(HasSubstr("Exception raised from"))) << log;
    const bool started = fs::exists(run + "/config.yaml");
    EXPECT_EQ(started, blocks > 2) << log;
    ASSERT_EQ(test::run_command(started ? fmt::format("{} train --resume {}", m, run) : train, &log), 0) << log;
    EXPECT_TRUE(fs::exists(run + "/adapter/adapter_model.safetensors")) << log;
  }
}

}  // namespace
}  // namespace motif
