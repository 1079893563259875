// Data-parallel `motif train` on loopback (2 processes × 1 thread, the tiny model, SynthShards):
// (a) 2 ranks × batch b step as 1 rank × batch 2b; (b) a worker killed with SIGKILL stops the run,
// the survivors name it, the last checkpoint is intact and `--resume` gives the uninterrupted run's
// adapter byte for byte; (c) a resume with another world size is refused; (d) ranks with other
// configs or shards are refused at start; (e) a rank that never arrives times out.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "distributed/world.h"
#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"
#include "weights/safetensors.h"

namespace motif {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The tiny run of every test: 6 steps, a checkpoint every 3, no in-run evaluation.
std::string train_args(const std::string& out, int batch, const std::string& extra = "") {
  return fmt::format("train --config {}/configs/tiny.yaml --out {} --set data.shards={} --set train.max_steps=6 "
                     "--set checkpoint.every_steps=3 --set eval.enabled=false --set train.log_every=1 "
                     "--set train.batch_size={} {}",
                     test::repo_root(), out, test::SynthShards::path(), batch, extra);
}

std::string launch(int nproc, const std::string& command, const std::string& env = "", const std::string& flags = "") {
  return fmt::format("{} {} launch --nproc-per-node {} --master-port {} --grace 5 {} -- {}", env, test::motif_binary(),
                     nproc, test::free_port(), flags, command);
}

// Two workers started by hand with torchrun's variables (an external launcher), each with its own
// arguments; their outputs in dir/rank0.log, dir/rank1.log. Returns "status0 status1".
std::string run_two_by_hand(const std::string& dir, const std::string& args0, const std::string& args1,
                            const std::string& env = "") {
  const auto common = fmt::format("WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT={} {}", test::free_port(), env);
  const auto script = fmt::format(
      "(RANK=0 {0} {1} {2} > {4}/rank0.log 2>&1; echo $? > {4}/status0) & "
      "(RANK=1 {0} {1} {3} > {4}/rank1.log 2>&1; echo $? > {4}/status1) & wait",
      common, test::motif_binary(), args0, args1, dir);
  std::string out;
  test::run_command("bash -c '" + script + "'", &out);
  auto status = [&](int r) {
    auto s = test::read_file(fmt::format("{}/status{}", dir, r));
    return s.substr(0, s.find('\n'));
  };
  return status(0) + " " + status(1);
}

std::vector<double> losses(const std::string& run) {
  std::vector<double> out;
  std::ifstream in(run + "/metrics.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j.contains("loss")) out.push_back(j["loss"].get<double>());
  }
  return out;
}

std::shared_ptr<weights::SafetensorsFile> adapter(const std::string& run) {
  return weights::SafetensorsFile::open(run + "/adapter/adapter_model.safetensors");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// (a) Over the same items (rank r takes items r, r + 2, …; one process takes them all in order),
// the losses agree to 2e-6 relative and the adapters to 1e-4 of their largest entry: the mean over
// 2b items is the mean of two means of b, in another summation order, and the all-reduce sums in
// fp32 — a few ulp per step, carried on by AdamW. LoRA B starts at 0 and moves by AdamW's
// normalised steps (about lr each), so its largest entry is ~3 lr after 6 warm-up steps and the
// rounding shows as a fraction of lr, not of the gradients: measured 1.7e-5 of the largest entry
// on a Zen 4 EPYC (layer 1 up_proj lora_B, 5.1e-8 = 5e-5 lr), under 1e-5 on Zen 5. A wrong
// average moves entries by whole steps (~lr = 3e-1 of the largest). LoRA dropout is off (each
// rank draws its own masks).
TEST(DataParallel, TwoRanksOfBatchBStepAsOneRankOfBatch2B) {
  for (const std::string mode : {"pairs", "groups"}) {
    const auto dir = test::temp_dir("dp_exact_" + mode);
    const int b = mode == "pairs" ? 4 : 1;
    const auto extra = "--set lora.dropout=0 --set train.batch_mode=" + mode;
    std::string out;
    ASSERT_EQ(test::run_command(test::motif_binary() + " " + train_args(dir + "/one", 2 * b, extra), &out), 0) << out;
    ASSERT_EQ(test::run_command(launch(2, train_args(dir + "/two", b, extra)), &out), 0) << out;
    EXPECT_THAT(out, HasSubstr(fmt::format("batch {} x accum 1 x 2 ranks = global batch {}", b, 2 * b)));
    EXPECT_THAT(out, HasSubstr("[rank 0] "));
    EXPECT_THAT(out, ::testing::Not(HasSubstr("[rank 1] "))) << "rank 0 only without --all-ranks";
    const auto one = losses(dir + "/one"), two = losses(dir + "/two");
    ASSERT_EQ(one.size(), 6u) << mode;
    ASSERT_EQ(two.size(), 6u) << mode;
    for (size_t i = 0; i < one.size(); ++i) EXPECT_NEAR(two[i], one[i], 2e-6 * std::abs(one[i])) << mode << " step " << i + 1;
    const auto a1 = adapter(dir + "/one"), a2 = adapter(dir + "/two");
    ASSERT_EQ(a1->tensors().size(), a2->tensors().size());
    for (const auto& [name, info] : a1->tensors()) {
      const auto x = a1->tensor(name), y = a2->tensor(name);
      const double scale = x.abs().max().item<double>();
      EXPECT_LE((x - y).abs().max().item<double>(), 1e-4 * scale) << mode << " " << name;
    }
    // Only rank 0 wrote the run folder.
    EXPECT_TRUE(fs::exists(dir + "/two/checkpoints/step-0000006/state.json"));
    const auto state = nlohmann::json::parse(test::read_file(dir + "/two/checkpoints/step-0000006/state.json"));
    EXPECT_EQ(state["world_size"], 2);
    EXPECT_EQ(state["streams"].size(), 2u);
    EXPECT_TRUE(weights::SafetensorsFile::open(dir + "/two/checkpoints/step-0000006/trainable.safetensors")
                    ->contains("rng.cpu.rank1"));
  }
}

// (b) and (c), with LoRA dropout on (every rank's generator state is in the checkpoint).
TEST(DataParallel, AKilledWorkerStopsTheRunAndResumeGivesTheUninterruptedAdapter) {
  const auto dir = test::temp_dir("dp_kill");
  std::string out;
  ASSERT_EQ(test::run_command(launch(2, train_args(dir + "/whole", 4)), &out), 0) << out;
  // Rank 1 writes nothing, so its fault point N is the end of step N: killed after step 5.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(test::run_command(launch(2, train_args(dir + "/killed", 4), "MOTIF_KILL_RANK=1 MOTIF_KILL_AT=5"), &out), 0);
  EXPECT_LT(seconds_since(t0), 60.0);
  EXPECT_THAT(out, HasSubstr("launch: rank 1 (local rank 1, pid"));
  EXPECT_THAT(out, HasSubstr("was killed by signal 9 (SIGKILL)"));
  EXPECT_THAT(out, HasSubstr("[rank 1] ")) << "a failed rank's last lines are shown";
  ASSERT_TRUE(fs::exists(dir + "/killed/checkpoints/step-0000003/state.json")) << out;
  EXPECT_FALSE(fs::exists(dir + "/killed/checkpoints/step-0000006"));
  EXPECT_FALSE(fs::exists(dir + "/killed/adapter"));
  // (c) another world size: refused, naming both sizes.
  EXPECT_EQ(test::run_command(test::motif_binary() + " train --resume " + dir + "/killed", &out), 2);
  EXPECT_THAT(out, HasSubstr("written by 2 rank(s), resumed with 1"));
  ASSERT_EQ(test::run_command(launch(2, "train --resume " + dir + "/killed"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("resumed"));
  EXPECT_EQ(test::read_file(dir + "/killed/adapter/adapter_model.safetensors"),
            test::read_file(dir + "/whole/adapter/adapter_model.safetensors"));
  EXPECT_EQ(losses(dir + "/killed"), losses(dir + "/whole"));
}

// (b) without a launcher to stop them: the survivor's error names the lost rank, within 60 s.
TEST(DataParallel, TheSurvivorOfAKilledPeerNamesIt) {
  const auto dir = test::temp_dir("dp_survivor");
  const auto args = train_args(dir + "/run", 4);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run_two_by_hand(dir, args, args, "MOTIF_KILL_RANK=1 MOTIF_KILL_AT=5"), "1 137");
  EXPECT_LT(seconds_since(t0), 60.0);
  EXPECT_THAT(test::read_file(dir + "/rank0.log"), HasSubstr("lost rank 1 (no heartbeat"));
}

// (d) Every rank's effective config, shards and trainable start are compared with rank 0's.
TEST(DataParallel, RanksStartedWithOtherConfigsOrShardsAreRefused) {
  const auto dir = test::temp_dir("dp_mismatch");
  const auto args = train_args(dir + "/a", 4);
  EXPECT_EQ(run_two_by_hand(dir, args, args + " --set optim.lr=0.5"), "1 1");
  for (const char* log : {"/rank0.log", "/rank1.log"}) {
    EXPECT_THAT(test::read_file(dir + log), HasSubstr("rank 1 started with other config than rank 0")) << log;
  }
  EXPECT_FALSE(fs::exists(dir + "/a/checkpoints")) << "no step was trained";
  // Other shards: the same demos with 5 negatives each instead of 10.
  const auto synth = fs::path(test::SynthShards::path()).parent_path().string() + "/synth";
  std::string out;
  ASSERT_EQ(test::run_command(fmt::format("{} build-shards --manifest {}/manifest.json --root {} --out {}/shards "
                                          "--representation traj --negatives 5 --image-size 28",
                                          test::motif_binary(), synth, synth, dir),
                              &out),
            0)
      << out;
  EXPECT_EQ(run_two_by_hand(dir, train_args(dir + "/b", 4), train_args(dir + "/b", 4, "--set data.shards=" + dir + "/shards")),
            "1 1");
  EXPECT_THAT(test::read_file(dir + "/rank0.log"), HasSubstr("rank 1 started with other"));
}

// (e) A rank alone in a world of 2 gives up after MOTIF_DIST_TIMEOUT.
TEST(DataParallel, AWorkerThatNeverArrivesTimesOut) {
  const auto dir = test::temp_dir("dp_alone");
  std::string out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(test::run_command(fmt::format("RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT={} "
                                          "MOTIF_DIST_TIMEOUT=3 {} {}",
                                          test::free_port(), test::motif_binary(), train_args(dir + "/run", 4)),
                              &out),
            1);
  EXPECT_LT(seconds_since(t0), 30.0);
  EXPECT_THAT(out, HasSubstr("rank 0 of 2: the rendezvous at 127.0.0.1:"));
  EXPECT_THAT(out, HasSubstr("did not complete within 3 s (MOTIF_DIST_TIMEOUT)"));
}

// Distributed eval over shards and rank over demo folders: ranks score disjoint batches, rank 0
// writes; every output file is byte-identical to one process's (at the same threads per process:
// the batches, and so the products, are the same).
TEST(DataParallel, EvalAndRankWriteTheOneProcessOutputs) {
  const auto dir = test::temp_dir("dp_eval");
  std::string out;
  ASSERT_EQ(test::run_command(test::motif_binary() + " " + train_args(dir + "/run", 8, "--set train.max_steps=2"), &out), 0)
      << out;
  // Batches of 4 pairs: each of the split's demo groups is a batch of its own, split over the ranks.
  const auto eval = fmt::format("eval --run {}/run --shards {} --split val --batch-size 4", dir,
                                test::SynthShards::path());
  ASSERT_EQ(test::run_command(fmt::format("MOTIF_THREADS=1 {} {} --out {}/one", test::motif_binary(), eval, dir), &out), 0)
      << out;
  const auto one_summary = out.substr(out.find("summary:"));
  ASSERT_EQ(test::run_command(launch(2, eval + " --out " + dir + "/two", "", "--all-ranks"), &out), 0) << out;
  EXPECT_THAT(out, ::testing::ContainsRegex("\\[rank 1\\] info: eval val: rank 1 of 2 scored [1-9][0-9]* of 12 pairs"));
  EXPECT_THAT(out, HasSubstr(one_summary.substr(0, one_summary.find('\n'))));
  const auto one = test::snapshot(dir + "/one"), two = test::snapshot(dir + "/two");
  ASSERT_GT(one.size(), 5u);
  EXPECT_EQ(one, two);

  const auto demos = fs::path(test::SynthShards::path()).parent_path().string() + "/synth/demos";
  const auto rank = fmt::format("rank --run {}/run --task 'brush the hair' --motion 'move downward' --demos {} "
                                "--batch-size 8",
                                dir, demos);
  ASSERT_EQ(test::run_command(fmt::format("MOTIF_THREADS=1 {} {} --out {}/one.csv", test::motif_binary(), rank, dir), &out), 0)
      << out;
  ASSERT_EQ(test::run_command(launch(2, rank + " --out " + dir + "/two.csv"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("scored: 40 of 40"));
  EXPECT_EQ(test::read_file(dir + "/two.csv"), test::read_file(dir + "/one.csv"));
  EXPECT_GT(test::read_file(dir + "/one.csv").size(), 40u * 20u);
}

// In-run evaluation under data-parallel training splits its batches over the ranks and records the
// one-process metrics. The learning rates are ~0, so the two runs evaluate the same weights.
TEST(DataParallel, InRunEvaluationSplitsItsBatchesAndRecordsTheOneProcessMetrics) {
  const auto dir = test::temp_dir("dp_in_run_eval");
  const std::string extra =
      "--set eval.enabled=true --set eval.every_steps=3 --set eval.batch_size=4 --set optim.lr=1e-30 "
      "--set optim.projector_lr=1e-30";
  std::string out;
  ASSERT_EQ(test::run_command("MOTIF_THREADS=1 " + test::motif_binary() + " " + train_args(dir + "/one", 8, extra), &out), 0)
      << out;
  ASSERT_EQ(test::run_command(launch(2, train_args(dir + "/two", 4, extra), "", "--all-ranks"), &out), 0) << out;
  EXPECT_THAT(out, ::testing::ContainsRegex("\\[rank 1\\] info: eval val: rank 1 of 2 scored [1-9][0-9]* of 12 pairs"));
  auto eval_lines = [](const std::string& run) {
    std::vector<std::string> lines;
    std::ifstream in(run + "/metrics.jsonl");
    for (std::string line; std::getline(in, line);) {
      if (line.find("\"eval_split\"") != std::string::npos) lines.push_back(line);
    }
    return lines;
  };
  const auto one = eval_lines(dir + "/one");
  EXPECT_EQ(one.size(), 2u);
  EXPECT_EQ(eval_lines(dir + "/two"), one);
}

// SIGTERM to the launcher reaches every worker: they stop, none is left running, and launch
// exits non-zero naming the signal.
TEST(DataParallel, LaunchForwardsSigtermToItsWorkers) {
  const auto dir = test::temp_dir("dp_sigterm");
  const auto run = launch(2, train_args(dir + "/run", 4, "--set train.max_steps=100000 --set checkpoint.every_steps=0"));
  std::string out;
  const auto t0 = std::chrono::steady_clock::now();
  test::run_command(fmt::format("bash -c '{} > {}/launch.log 2>&1 & pid=$!; "
                                "for i in $(seq 1 600); do grep -q \"step 2/\" {}/launch.log && break; sleep 0.1; done; "
                                "kill -TERM $pid; wait $pid; echo $? > {}/status'",
                                run, dir, dir, dir),
                    &out);
  EXPECT_LT(seconds_since(t0), 60.0);
  const auto log = test::read_file(dir + "/launch.log");
  EXPECT_THAT(log, HasSubstr("step 2/100000")) << "the workers were training";
  EXPECT_THAT(log, HasSubstr("launch: stopped by signal 15 (SIGTERM); forwarded to the workers")) << log;
  EXPECT_NE(test::read_file(dir + "/status"), "0\n");
  std::string left;
  // "[-]-out": the regex matches the workers' "--out DIR/run" but not this shell's own command line.
  test::run_command(fmt::format("pgrep -f -- '[-]-out {}/run' || true", dir), &left);
  EXPECT_EQ(left, "") << "no worker outlives the launcher";
}

TEST(DataParallel, TheEnvironmentIsCheckedVariableByVariable) {
  using distributed::world_from;
  EXPECT_FALSE(world_from({}).distributed());
  const auto w = world_from({{"RANK", "3"}, {"WORLD_SIZE", "4"}, {"LOCAL_RANK", "1"}, {"LOCAL_WORLD_SIZE", "2"},
                             {"MASTER_ADDR", "node0"}, {"MASTER_PORT", "29400"}, {"MOTIF_DIST_TIMEOUT", "12"}});
  EXPECT_EQ(w.rank, 3);
  EXPECT_EQ(w.world_size, 4);
  EXPECT_EQ(w.local_rank, 1);
  EXPECT_EQ(w.master_addr, "node0");
  EXPECT_EQ(w.master_port, 29400);
  EXPECT_EQ(w.timeout.count(), 12);
  auto message = [](const std::map<std::string, std::string>& env) {
    try {
      world_from(env);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}),
              HasSubstr("RANK=2 is not below WORLD_SIZE=2"));
  EXPECT_THAT(message({{"WORLD_SIZE", "two"}}), HasSubstr("WORLD_SIZE=two: expected an integer"));
  EXPECT_THAT(message({{"RANK", "0"}, {"WORLD_SIZE", "2"}}), HasSubstr("needs RANK, MASTER_ADDR and MASTER_PORT"));
  EXPECT_THAT(message({{"MASTER_PORT", "70000"}}), HasSubstr("MASTER_PORT=70000"));
}

TEST(DataParallel, LaunchReportsAFailingCommandAndShowsEveryRankOnRequest) {
  std::string out;
  EXPECT_EQ(test::run_command(launch(2, "train --config /nonexistent.yaml --out /tmp/never"), &out), 1);
  EXPECT_THAT(out, HasSubstr("exited with status 2"));
  EXPECT_EQ(test::run_command(fmt::format("{} launch --nproc-per-node 2 --all-ranks --master-port {} -- synth --help",
                                          test::motif_binary(), test::free_port()),
                              &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("[rank 0] "));
  EXPECT_THAT(out, HasSubstr("[rank 1] "));
  EXPECT_EQ(test::run_command(test::motif_binary() + " launch --nproc-per-node 0 -- train", &out), 2);
  EXPECT_THAT(out, HasSubstr("--nproc-per-node 0"));
}

}  // namespace
}  // namespace motif
