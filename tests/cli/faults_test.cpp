// Faults against the built binary (docs/outputs.md). Every writing command on a full disk — a
// file-size limit (RLIMIT_FSIZE, `ulimit -f`) with SIGXFSZ ignored, so writes fail with EFBIG as
// on a full filesystem — ends with one clean error line and exit 1 or 2, never a signal; the output
// it would have replaced is intact byte for byte, no temporary file is left beside it, and the same
// command succeeds once there is room. Two writers of one output at once leave one writer's
// complete output.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "train/train_config.h"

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

  // Runs `a` and `b` at the same time; their exit codes and logs.
  static std::pair<std::pair<int, int>, std::string> concurrently(const std::string& a, const std::string& b) {
    const auto tag = dir + "/concurrent";
    std::string log;
    test::run_command(fmt::format("({0} > {2}.a.log 2>&1; echo $? > {2}.a.rc) & ({1} > {2}.b.log 2>&1; echo $? > {2}.b.rc) & "
                                  "wait", a, b, tag), &log);
    const int ra = std::stoi(test::read_file(tag + ".a.rc")), rb = std::stoi(test::read_file(tag + ".b.rc"));
    return {{ra, rb}, test::read_file(tag + ".a.log") + "\n---\n" + test::read_file(tag + ".b.log")};
  }

  // Two writers of one folder output (`command` + `a_args` / + `b_args`): both succeed and the
  // output is exactly one of the two complete versions, with nothing left beside it.
  static void expect_one_complete_version(const std::string& command, const std::string& a_args,
                                          const std::string& b_args, const std::string& output) {
    std::string log;
    std::map<std::string, std::string> versions[2];
    for (int k = 0; k < 2; ++k) {
      fs::remove_all(output);
      ASSERT_EQ(test::run_command(fmt::format("{} {}", command, k == 0 ? a_args : b_args), &log), 0) << log;
      versions[k] = test::snapshot(output);
      ASSERT_FALSE(versions[k].empty());
    }
    ASSERT_NE(versions[0], versions[1]) << "the two versions must differ for the test to mean anything";
    fs::remove_all(output);
    const auto [codes, logs] = concurrently(command + " " + a_args, command + " " + b_args);
    EXPECT_EQ(codes.first, 0) << logs;
    EXPECT_EQ(codes.second, 0) << logs;
    const auto final_version = test::snapshot(output);
    EXPECT_TRUE(final_version == versions[0] || final_version == versions[1])
        << output << " mixes the two writers' files (" << final_version.size() << " files)";
    EXPECT_TRUE(test::write_leftovers(output).empty()) << fmt::format("{}", fmt::join(test::write_leftovers(output), ", "));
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

// A split's report files are one set: a full disk after the small tables were written (4 blocks:
// the first file past 2 KB fails) leaves every file of the previous report as it was, not new
// tables beside old predictions. The two reports differ (another threshold), so a mix would show.
TEST_F(Faults, EvalReportSetIsReplacedWholeOrNotAtAll) {
  const auto eval = [&](const char* threshold) {
    return fmt::format("{} eval --run {}/run --shards {}/shards --split train --threshold {} --out {}/report-set", m, dir,
                       dir, threshold, dir);
  };
  std::string log;
  ASSERT_EQ(test::run_command(eval("0.99"), &log), 0) << log;
  const auto before = test::snapshot(dir + "/report-set");
  ASSERT_GE(before.size(), 8u);
  bool some_file_is_small = false, some_file_is_large = false;
  for (const auto& [name, bytes] : before) {
    some_file_is_small |= bytes.size() < 4 * 512;
    some_file_is_large |= bytes.size() > 4 * 512;
  }
  ASSERT_TRUE(some_file_is_small && some_file_is_large) << "the limit must fall inside the report";
  const int code = test::run_command(fmt::format("ulimit -f 4; trap '' XFSZ; {}", eval("0.01")), &log);
  EXPECT_EQ(code, 1) << log;
  EXPECT_TRUE(test::snapshot(dir + "/report-set") == before) << "a failed report replaced part of the previous one";
  EXPECT_TRUE(test::write_leftovers(dir + "/report-set").empty());
  ASSERT_EQ(test::run_command(eval("0.01"), &log), 0) << log;
  EXPECT_FALSE(test::snapshot(dir + "/report-set") == before) << "the reports must differ for the test to mean anything";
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

// Concurrent writers (docs/outputs.md): two synth, convert or build-shards into one folder end with one
// writer's complete output; two train into one run folder: one runs, the other is refused, and the
// folder is the winner's run alone.
TEST_F(Faults, ConcurrentWritersLeaveOneCompleteVersion) {
  expect_one_complete_version(fmt::format("{} synth --out {}/synth-c --human 2 --robot 2 --frames 8 --frame-size 48", m, dir),
                              "--seed 1", "--seed 2", dir + "/synth-c");
  expect_one_complete_version(fmt::format("{} convert --in {} --out {}/ckpt-c", m, test::fixture("hf-tiny"), dir),
                              "--dtype f32", "--dtype bf16", dir + "/ckpt-c");
  expect_one_complete_version(fmt::format("{1} build-shards --manifest {0}/synth/manifest.json --root {0}/synth "
                                          "--out {0}/shards-c --image-size 28", dir, m),
                              "--negatives 1", "--negatives 2", dir + "/shards-c");
}

// Two evals of one split into one folder: the folder ends with one of the two whole report sets.
TEST_F(Faults, ConcurrentEvalsLeaveOneWholeReportSet) {
  expect_one_complete_version(fmt::format("{} eval --run {}/run --shards {}/shards --split train --out {}/report-c", m,
                                          dir, dir, dir),
                              "--threshold 0.99", "--threshold 0.01", dir + "/report-c");
}

// Two cache-features on one shard folder: one writes, the other is refused while it runs (or runs
// after it); every shard then holds one writer's features, never a mix of the two dtypes.
TEST_F(Faults, ConcurrentCacheFeaturesWriteOneVersion) {
  const auto shards = dir + "/shards-cc";
  fs::copy(dir + "/shards", shards, fs::copy_options::recursive);
  const auto cache = [&](const char* dtype) {
    return fmt::format("{} cache-features --shards {} --run {}/run --force --dtype {}", m, shards, dir, dtype);
  };
  std::map<std::string, std::string> versions[2];
  std::string log;
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(test::run_command(cache(k == 0 ? "f32" : "bf16"), &log), 0) << log;
    versions[k] = test::snapshot(shards);
  }
  ASSERT_NE(versions[0], versions[1]);
  const auto [codes, logs] = concurrently(cache("f32"), cache("bf16"));
  EXPECT_TRUE(codes.first == 0 || codes.second == 0) << logs;
  if (codes.first != 0 || codes.second != 0) {
    EXPECT_THAT(logs, HasSubstr("in use by another process"));
  }
  const auto final_version = test::snapshot(shards);
  EXPECT_TRUE(final_version == versions[0] || final_version == versions[1]) << "the shards mix two writers' features\n"
                                                                             << logs;
  EXPECT_TRUE(test::write_leftovers(shards).empty());
}

TEST_F(Faults, ConcurrentTrainsIntoOneRunFolderRunOneAndRefuseTheOther) {
  const auto train = [&](const std::string& run, int seed) {
    return fmt::format("{} train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={}/shards "
                       "--set train.max_steps=3 --set eval.enabled=false --set train.seed={} --out {}",
                       m, test::repo_root(), test::fixture("hf-tiny/tokenizer/tokenizer.model"), dir, seed, run);
  };
  std::string log;
  std::string adapters[2];
  for (int seed = 0; seed < 2; ++seed) {
    const auto reference = fmt::format("{}/train-ref-{}", dir, seed);
    ASSERT_EQ(test::run_command(train(reference, seed + 1), &log), 0) << log;
    adapters[seed] = test::read_file(reference + "/adapter/adapter_model.safetensors");
  }
  ASSERT_NE(adapters[0], adapters[1]);
  const auto run = dir + "/train-c";
  const auto [codes, logs] = concurrently(train(run, 1), train(run, 2));
  EXPECT_TRUE((codes.first == 0) != (codes.second == 0)) << "exactly one may run:\n" << logs;
  EXPECT_TRUE(logs.find("in use by another process") != std::string::npos ||
              logs.find("already holds a run") != std::string::npos) << logs;
  const int winner = codes.first == 0 ? 0 : 1;
  EXPECT_TRUE(test::read_file(run + "/adapter/adapter_model.safetensors") == adapters[winner]) << logs;
  EXPECT_EQ(train::load_train_config(run + "/config.yaml").train.seed, static_cast<uint64_t>(winner + 1))
      << "the run folder's config is not the winner's";
}

}  // namespace
}  // namespace motif
