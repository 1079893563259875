// Crash consistency (docs/outputs.md): every writing command killed with SIGKILL at seeded fault
// points (common/fault_points.h: after a temporary file is complete, between shards, before and
// inside the swap, after a training step) leaves its output absent, the previous version byte for
// byte, or the complete new one; the rerun succeeds and leaves no leftovers beside the output.
// A training run killed anywhere resumes to the uninterrupted run's adapter, byte for byte.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;

using Snapshot = std::map<std::string, std::string>;  // relative path -> bytes (test::snapshot)

std::set<std::string> names(const Snapshot& s) {
  std::set<std::string> out;
  for (const auto& [name, bytes] : s) out.insert(name);
  return out;
}

// How many fault points `command` passes when nothing kills it.
int fault_points(const std::string& command) {
  std::string log;
  EXPECT_EQ(test::run_command("MOTIF_FAULT_TRACE=1 " + command, &log), 0) << log;
  std::istringstream lines(log);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) n += line.rfind("fault point ", 0) == 0 ? 1 : 0;
  return n;
}

// Up to `count` distinct points in [1, n], seeded, always with the last two (inside the swap).
std::vector<int> chosen_points(int n, int count, unsigned seed) {
  std::vector<int> all;
  for (int i = 1; i <= n; ++i) all.push_back(i);
  if (n <= count) return all;
  std::vector<int> picked{n, n - 1};
  std::mt19937 rng(seed);
  std::shuffle(all.begin(), all.end() - 2, rng);
  picked.insert(picked.end(), all.begin(), all.begin() + (count - 2));
  std::sort(picked.begin(), picked.end());
  return picked;
}

struct CrashConsistency : ::testing::Test {
  std::string dir = test::temp_dir("crash");
  std::string m = test::motif_binary() + " --threads 1";

  // `previous` writes the earlier version of `output`, `next` the new one; `next` is killed at each
  // chosen fault point and the output checked.
  void expect_consistent(const std::string& previous, const std::string& next, const std::string& output,
                         unsigned seed) {
    std::string log;
    const auto reference = output + "-reference";
    ASSERT_EQ(test::run_command(fmt::format("{} && mv {} {}", next, output, reference), &log), 0) << log;
    const auto complete = names(test::snapshot(reference));
    const int n = fault_points(next);
    ASSERT_GE(n, 3) << next;
    fs::remove_all(output);
    ASSERT_EQ(test::run_command(previous, &log), 0) << log;
    const auto before = test::snapshot(output);
    for (const int point : chosen_points(n, 10, seed)) {
      if (test::snapshot(output) != before) {
        ASSERT_EQ(test::run_command(previous, &log), 0) << log;
      }
      const int code = test::run_command(fmt::format("MOTIF_KILL_AT={} {}", point, next), &log);
      EXPECT_EQ(code, 128 + 9) << "point " << point << " of " << n << " did not kill: " << log;
      const auto after = test::snapshot(output);
      const bool previous_intact = after == before;
      const bool new_complete = names(after) == complete;
      EXPECT_TRUE(previous_intact || new_complete)
          << "killed at point " << point << " of " << n << ": " << output << " is neither the previous version nor "
          << "the complete new one (" << after.size() << " files)";
      ASSERT_EQ(test::run_command(next, &log), 0) << "rerun after the kill at point " << point << ":\n" << log;
      EXPECT_EQ(names(test::snapshot(output)), complete) << "point " << point;
      EXPECT_TRUE(test::write_leftovers(output).empty()) << "point " << point << ": " << fmt::format("{}", fmt::join(test::write_leftovers(output), ", "));
    }
  }
};

TEST_F(CrashConsistency, Synth) {
  const auto args = fmt::format("synth --out {}/data --human 2 --robot 2 --frames 8 --frame-size 48", dir);
  expect_consistent(fmt::format("{} {} --seed 1", m, args), fmt::format("{} {} --seed 2", m, args), dir + "/data", 1);
}

TEST_F(CrashConsistency, BuildShards) {
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("{} synth --out {}/data --human 3 --robot 3 --frames 8 --frame-size 48", m, dir),
                              &log), 0) << log;
  const auto args = fmt::format("build-shards --manifest {0}/data/manifest.json --root {0}/data --out {0}/shards "
                                "--image-size 28 --demos-per-shard 2", dir);
  expect_consistent(fmt::format("{} {} --negatives 1", m, args), fmt::format("{} {} --negatives 2", m, args),
                    dir + "/shards", 2);
}

TEST_F(CrashConsistency, ConvertAndMerge) {
  const auto convert = fmt::format("{} convert --in {} --out {}/ckpt --dtype", m, test::fixture("hf-tiny"), dir);
  expect_consistent(convert + " f32", convert + " bf16", dir + "/ckpt", 3);
  const auto adapter = dir + "/peft";
  fs::create_directories(adapter);
  fs::copy_file(test::fixture("hf-tiny/adapter_config.json"), adapter + "/adapter_config.json");
  fs::copy_file(test::fixture("hf-tiny/lora_adapter.safetensors"), adapter + "/adapter_model.safetensors");
  const auto merge = fmt::format("{} merge --model {} --adapter {} --out {}/merged --dtype", m, test::fixture("hf-tiny"),
                                 adapter, dir);
  expect_consistent(merge + " f32", merge + " bf16", dir + "/merged", 4);
}

// A run killed at any of its fault points (steps, checkpoint files, the swaps of checkpoint and
// adapter folders) resumes to the uninterrupted run's adapter.
TEST_F(CrashConsistency, TrainResumesToTheSameAdapterFromAnyKill) {
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("{0} synth --out {1}/data --human 3 --robot 3 --frames 8 --frame-size 48 && {0} "
                                          "build-shards --manifest {1}/data/manifest.json --root {1}/data --out {1}/shards "
                                          "--negatives 2 --image-size 28", m, dir), &log), 0) << log;
  const auto train = [&](const std::string& run) {
    return fmt::format("{} train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={}/shards "
                       "--set train.max_steps=4 --set checkpoint.every_steps=2 --set eval.enabled=false --out {}",
                       m, test::repo_root(), test::fixture("hf-tiny/tokenizer/tokenizer.model"), dir, run);
  };
  ASSERT_EQ(test::run_command(train(dir + "/reference"), &log), 0) << log;
  const auto adapter = test::read_file(dir + "/reference/adapter/adapter_model.safetensors");
  const int n = fault_points(train(dir + "/counted"));
  ASSERT_GE(n, 10);
  for (const int point : chosen_points(n, 10, 5)) {
    const auto run = fmt::format("{}/run-{}", dir, point);
    const int code = test::run_command(fmt::format("MOTIF_KILL_AT={} {}", point, train(run)), &log);
    EXPECT_EQ(code, 128 + 9) << "point " << point << " of " << n << ": " << log;
    // Before config.yaml the run never started: the same command starts it; afterwards --resume.
    const bool started = fs::exists(run + "/config.yaml");
    ASSERT_EQ(test::run_command(started ? fmt::format("{} train --resume {}", m, run) : train(run), &log), 0)
        << "point " << point << ":\n" << log;
    EXPECT_TRUE(test::read_file(run + "/adapter/adapter_model.safetensors") == adapter)
        << "killed at point " << point << " of " << n << ", the resumed adapter differs";
  }
}

}  // namespace
}  // namespace motif
