// `motif train` end to end on the tiny model: the loss falls, a run killed with SIGKILL resumes to
// byte-identical adapters, keep-last-N checkpoint rotation, refusing to overwrite a run, and a
// non-finite loss stopping the run with the step and the last good checkpoint.
//
// The shards are built once per test binary (Shards::path(), on first use) by running `motif synth`
// and `motif build-shards` into a temp dir.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"
#include "common/folder_lock.h"
#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"
#include "train/session.h"
#include "train/train_config.h"
#include "train/trainer.h"
#include "weights/safetensors.h"

namespace motif::train {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

using Shards = test::SynthShards;

struct TrainerTest : ::testing::Test {
  std::string dir = test::temp_dir("trainer");

  void SetUp() override { ASSERT_FALSE(Shards::path().empty()) << "no shards to train on"; }

  // `motif train` on configs/tiny.yaml with the test's shards and tokenizer, plus `extra`.
  static std::string train_command(const std::string& run, const std::string& extra) {
    return fmt::format("{} train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={} "
                       "--set train.threads=1 --set eval.max_items=16 --out {} {}",
                       test::motif_binary(), test::repo_root(), test::fixture("hf-tiny/tokenizer/tokenizer.model"),
                       Shards::path(), run, extra);
  }

  // Losses of RUN/metrics.jsonl in file order (lines with "loss").
  static std::vector<double> losses(const std::string& run) {
    std::vector<double> out;
    std::ifstream in(run + "/metrics.jsonl");
    std::string line;
    while (std::getline(in, line)) {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("loss")) out.push_back(j.at("loss").get<double>());
    }
    return out;
  }

  // Each metrics.jsonl line as "step loss" (or "step eval"): what a resume must not duplicate or change.
  static std::vector<std::string> metric_lines(const std::string& run) {
    std::vector<std::string> out;
    std::ifstream in(run + "/metrics.jsonl");
    std::string line;
    while (std::getline(in, line)) {
      const auto j = nlohmann::json::parse(line);
      out.push_back(fmt::format("{} {}", j.at("step").get<int64_t>(),
                                j.contains("loss") ? fmt::format("{:.17g}", j.at("loss").get<double>()) : "eval"));
    }
    return out;
  }

  static std::vector<std::string> checkpoint_names(const std::string& run) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(run + "/checkpoints")) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

double mean(const std::vector<double>& v, size_t from, size_t to) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

TEST_F(TrainerTest, LossFalls) {
  const auto run = dir + "/run";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set train.max_steps=40 --set train.batch_size=8 "
                                                 "--set optim.lr=1e-3 --set optim.projector_lr=1e-3 "
                                                 "--set checkpoint.every_steps=0"),
                              &log),
            0)
      << log;
  const auto l = losses(run);
  ASSERT_EQ(l.size(), 40u) << test::read_file(run + "/metrics.jsonl");
  const double first = mean(l, 0, 5), last = mean(l, l.size() - 10, l.size());
  EXPECT_LT(last, 0.5 * first) << "first 5 steps: " << first << ", last 10 steps: " << last;
  EXPECT_TRUE(fs::exists(run + "/adapter/adapter_model.safetensors"));
  EXPECT_TRUE(fs::exists(run + "/adapter/adapter_config.json"));
}

TEST_F(TrainerTest, SharedPrefixGroupModeLossFalls) {
  const auto run = dir + "/groups";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set train.batch_mode=groups --set train.batch_size=1 "
                                                 "--set train.max_steps=30 --set optim.lr=1e-3 "
                                                 "--set optim.projector_lr=1e-3 --set checkpoint.every_steps=0"),
                              &log),
            0)
      << log;
  const auto l = losses(run);
  ASSERT_EQ(l.size(), 30u) << test::read_file(run + "/metrics.jsonl");
  const double first = mean(l, 0, 5), last = mean(l, l.size() - 10, l.size());
  EXPECT_LT(last, 0.5 * first) << "first 5 steps: " << first << ", last 10 steps: " << last;
  EXPECT_THAT(test::read_file(run + "/config.yaml"), HasSubstr("batch_mode: groups"));
  EXPECT_TRUE(fs::exists(run + "/adapter/adapter_model.safetensors"));
}

// Run A: 24 steps uninterrupted. Run B: same config, SIGKILLed once step-0000008 is on disk, then
// `motif train --resume`. The final adapters, trainable tensors and the last checkpoint's tensors
// (which include the CPU RNG state) must be byte-identical.
TEST_F(TrainerTest, KilledRunResumesToIdenticalAdapter) {
  const auto run_a = dir + "/a", run_b = dir + "/b";
  const std::string args = "--set train.max_steps=24 --set checkpoint.every_steps=8 --set checkpoint.keep_last=3";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run_a, args), &log), 0) << log;

  const auto b_log = dir + "/b.log";
  const std::string cmd = "exec " + train_command(run_b, args) + " > " + b_log + " 2>&1";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto marker = run_b + "/checkpoints/step-0000008/state.json";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int status = 0;
  bool exited = false;
  while (!fs::exists(marker) && std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  }
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "run B was not killed mid-run (exited: " << exited << ")\n"
      << test::read_file(b_log);
  ASSERT_TRUE(fs::exists(marker)) << test::read_file(b_log);
  ASSERT_FALSE(fs::exists(run_b + "/adapter")) << "run B finished before the kill";
  ASSERT_FALSE(fs::exists(run_b + "/checkpoints/step-0000016")) << "the kill landed too late";

  ASSERT_EQ(test::run_command(fmt::format("{} train --resume {}", test::motif_binary(), run_b), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("resumed"));
  for (const auto* file : {"adapter/adapter_model.safetensors", "adapter/non_lora_trainables.safetensors",
                           "trainable.safetensors", "checkpoints/step-0000024/trainable.safetensors"}) {
    const auto a = test::read_file(run_a + "/" + file), b = test::read_file(run_b + "/" + file);
    ASSERT_FALSE(a.empty()) << file;
    EXPECT_TRUE(a == b) << file << " differs between the uninterrupted and the resumed run";
  }
  // (optimizer.pt is not compared byte for byte: LibTorch keys its state by TensorImpl address, which
  // differs between processes. Wrong Adam moments after the resume would change the adapters.)
  // The losses of the steps after the resume point match the uninterrupted run's.
  const auto la = losses(run_a), lb = losses(run_b);
  ASSERT_EQ(la.size(), 24u);
  ASSERT_GE(lb.size(), 24u);
  for (size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(la[la.size() - 16 + i], lb[lb.size() - 16 + i]) << "step " << 9 + i;
  }
  for (const auto& name : checkpoint_names(run_b)) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
}

TEST_F(TrainerTest, KeepsLastNCheckpointsAndRefusesToOverwriteARun) {
  const auto run = dir + "/run";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set train.max_steps=12 --set checkpoint.every_steps=4 "
                                                 "--set checkpoint.keep_last=2 --set train.seed=5"),
                              &log),
            0)
      << log;
  EXPECT_EQ(checkpoint_names(run), (std::vector<std::string>{"step-0000008", "step-0000012"}));
  for (const auto* f : {"trainable.safetensors", "optimizer.pt", "state.json"}) {
    EXPECT_TRUE(fs::exists(run + "/checkpoints/step-0000012/" + f)) << f;
  }
  const auto state = nlohmann::json::parse(test::read_file(run + "/checkpoints/step-0000012/state.json"));
  EXPECT_EQ(state.at("step").get<int64_t>(), 12);

  // The resolved config is in the run folder and reloads to what was run.
  const auto saved = load_train_config(run + "/config.yaml");
  EXPECT_EQ(saved.train.max_steps, 12);
  EXPECT_EQ(saved.train.seed, 5u);
  EXPECT_EQ(saved.checkpoint.every_steps, 4);
  EXPECT_EQ(saved.checkpoint.keep_last, 2);
  EXPECT_EQ(saved.data.shards, Shards::path());
  EXPECT_EQ(saved.output_dir, run);
  const auto expected = load_train_config(
      test::repo_root() + "/configs/tiny.yaml",
      {"tokenizer=" + test::fixture("hf-tiny/tokenizer/tokenizer.model"), "data.shards=" + Shards::path(),
       "train.threads=1", "eval.max_items=16", "train.max_steps=12", "checkpoint.every_steps=4",
       "checkpoint.keep_last=2", "train.seed=5", "output.dir=" + run});
  EXPECT_EQ(to_yaml(saved), to_yaml(expected));

  // A second run into the same folder is refused, pointing at --resume; the run is untouched.
  const auto before = test::read_file(run + "/adapter/adapter_model.safetensors");
  EXPECT_NE(test::run_command(train_command(run, "--set train.max_steps=12"), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("already holds a run"));
  EXPECT_THAT(log, HasSubstr("--resume " + run));
  EXPECT_TRUE(test::read_file(run + "/adapter/adapter_model.safetensors") == before);
  EXPECT_EQ(checkpoint_names(run), (std::vector<std::string>{"step-0000008", "step-0000012"}));
}

// The run folder under faults (train/trainer.h): a corrupt newest checkpoint is skipped by name and
// the older one continues the run to the same adapter; the metrics log is cut back to the resumed
// step (no duplicate lines, a cut-off line dropped); leftovers of interrupted writes are removed; a
// run killed inside its first checkpoint starts again from step 0 on --resume; a folder another
// process holds is refused.
TEST_F(TrainerTest, ResumeSkipsACorruptCheckpointAndRecoversAnUnfinishedFirstOne) {
  const auto run = dir + "/run";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set train.max_steps=8 --set checkpoint.every_steps=4 "
                                                 "--set checkpoint.keep_last=3"), &log), 0) << log;
  const auto adapter = test::read_file(run + "/adapter/adapter_model.safetensors");
  const auto metrics = metric_lines(run);
  const pid_t gone = [] {
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    ::waitpid(child, nullptr, 0);
    return child;
  }();
  // step 8's optimizer state cut short; a half line; leftovers of a writer that died.
  const auto optimizer = run + "/checkpoints/step-0000008/optimizer.pt";
  const auto bytes = test::read_file(optimizer);
  { std::ofstream(optimizer, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2); }
  { std::ofstream(run + "/metrics.jsonl", std::ios::app) << "{\"step\": 9, \"lo"; }
  fs::create_directories(fmt::format("{}/checkpoints/step-0000012.tmp.{}", run, gone));
  { std::ofstream(fmt::format("{}/trainable.safetensors.tmp.{}", run, gone)) << "half"; }

  ASSERT_EQ(test::run_command(fmt::format("{} train --resume {}", test::motif_binary(), run), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("skipping checkpoint " + run + "/checkpoints/step-0000008"));
  EXPECT_THAT(log, HasSubstr("optimizer.pt"));
  EXPECT_THAT(log, HasSubstr("at step 4/8"));
  EXPECT_TRUE(test::read_file(run + "/adapter/adapter_model.safetensors") == adapter);
  EXPECT_EQ(metric_lines(run), metrics) << "steps 5..8 once each, nothing else";
  EXPECT_FALSE(fs::exists(fmt::format("{}/checkpoints/step-0000012.tmp.{}", run, gone)));
  EXPECT_FALSE(fs::exists(fmt::format("{}/trainable.safetensors.tmp.{}", run, gone)));

  // Killed inside its first checkpoint: only a temporary checkpoint folder. A fresh train points at
  // --resume, which starts the run again and ends where the uninterrupted run did.
  const auto first = dir + "/first";
  ASSERT_EQ(test::run_command(train_command(first, "--set train.max_steps=8 --set checkpoint.every_steps=4 "
                                                   "--set checkpoint.keep_last=3"), &log), 0) << log;
  fs::remove_all(first + "/adapter");
  fs::remove_all(first + "/checkpoints/step-0000008");
  fs::rename(first + "/checkpoints/step-0000004", fmt::format("{}/checkpoints/step-0000004.tmp.{}", first, gone));
  EXPECT_NE(test::run_command(train_command(first, "--set train.max_steps=8"), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("--resume " + first));
  ASSERT_EQ(test::run_command(fmt::format("{} train --resume {}", test::motif_binary(), first), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("starting the run again from step 0"));
  EXPECT_TRUE(test::read_file(first + "/adapter/adapter_model.safetensors") == adapter);
  EXPECT_EQ(metric_lines(first), metrics);

  // Another process holds the folder (a train still running): refused, naming it; nothing changes.
  {
    FolderLock held(run, "motif train (test)");
    EXPECT_NE(test::run_command(fmt::format("{} train --resume {}", test::motif_binary(), run), &log), 0) << log;
    EXPECT_THAT(log, HasSubstr("in use by another process (pid " + std::to_string(::getpid())));
  }
  EXPECT_TRUE(test::read_file(run + "/adapter/adapter_model.safetensors") == adapter);
}

// An evaluation split the shards lack is an error before the first step (nothing trained is lost);
// with evaluation off the same run trains to its adapter.
TEST_F(TrainerTest, MissingEvalSplitFailsBeforeTrainingUnlessEvaluationIsOff) {
  const auto run = dir + "/run";
  std::string log;
  EXPECT_EQ(test::run_command(train_command(run, "--set train.max_steps=3 --set eval.split=holdout"), &log), 2) << log;
  EXPECT_THAT(log, HasSubstr("eval.split 'holdout'"));
  EXPECT_THAT(log, HasSubstr("splits present:"));
  EXPECT_THAT(log, HasSubstr("eval.enabled=false"));
  EXPECT_THAT(log, Not(HasSubstr("step 1/3")));
  EXPECT_FALSE(fs::exists(run + "/checkpoints"));
  EXPECT_FALSE(fs::exists(run + "/config.yaml"));  // checked before the run folder is made

  const auto off = dir + "/off";
  ASSERT_EQ(test::run_command(train_command(off, "--set train.max_steps=3 --set eval.split=holdout "
                                                 "--set eval.enabled=false"),
                              &log),
            0)
      << log;
  EXPECT_THAT(log, HasSubstr("training without in-run evaluation"));
  EXPECT_TRUE(fs::exists(off + "/adapter/adapter_model.safetensors"));
  EXPECT_TRUE(fs::exists(off + "/trainable.safetensors"));
  EXPECT_TRUE(fs::exists(off + "/checkpoints/step-0000003/state.json"));
  EXPECT_FALSE(fs::exists(off + "/best"));
  EXPECT_FALSE(load_train_config(off + "/config.yaml").eval.enabled);
}

// The trained weights are on disk before the last evaluation runs: an evaluation that fails
// (here: always) leaves RUN/adapter and RUN/trainable.safetensors behind.
TEST_F(TrainerTest, FailingFinalEvaluationKeepsTheTrainedWeights) {
  const auto run = dir + "/run";
  const auto config = load_train_config(
      test::repo_root() + "/configs/tiny.yaml",
      {"tokenizer=" + test::fixture("hf-tiny/tokenizer/tokenizer.model"), "data.shards=" + Shards::path(),
       "train.threads=1", "train.max_steps=2", "eval.every_steps=0", "output.dir=" + run});
  int calls = 0;
  const InRunEvaluator failing = [&](Session&, const data::FeatureCachePolicy&, int64_t) -> std::optional<EvalOutcome> {
    ++calls;
    throw DataError("evaluation failed");
  };
  EXPECT_THROW(run_training(config, failing), DataError);
  EXPECT_EQ(calls, 1);  // only the final evaluation, after step 2
  EXPECT_TRUE(fs::exists(run + "/adapter/adapter_model.safetensors"));
  EXPECT_TRUE(fs::exists(run + "/trainable.safetensors"));
}

// A run folder records absolute paths: trained with paths relative to one working directory, it
// resumes from any other.
TEST_F(TrainerTest, RunFolderRecordsAbsolutePathsAndResumesFromAnyDirectory) {
  const auto shards_rel = fs::relative(Shards::path(), dir).string();
  ASSERT_FALSE(fs::path(shards_rel).is_absolute());
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("cd {} && {} train --config {}/configs/tiny.yaml --set tokenizer={} "
                                          "--set data.shards={} --set train.threads=1 --set eval.max_items=8 "
                                          "--set train.max_steps=2 --out run",
                                          dir, test::motif_binary(), test::repo_root(),
                                          test::fixture("hf-tiny/tokenizer/tokenizer.model"), shards_rel),
                              &log),
            0)
      << log;
  const auto run = dir + "/run";
  const auto saved = load_train_config(run + "/config.yaml");
  EXPECT_EQ(fs::path(saved.data.shards), fs::absolute(fs::path(dir) / shards_rel).lexically_normal());
  EXPECT_TRUE(fs::path(saved.output_dir).is_absolute());
  EXPECT_TRUE(fs::path(saved.tokenizer).is_absolute());
  // Finished: resuming from / has nothing left to train, but must find every input.
  ASSERT_EQ(test::run_command(fmt::format("cd / && {} train --resume {}", test::motif_binary(), run), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("done: 2 steps"));
}

TEST_F(TrainerTest, NonFiniteLossStopsWithStepAndLastGoodCheckpoint) {
  const auto run = dir + "/run";
  std::string log;
  const int rc = test::run_command(train_command(run, "--set train.max_steps=20 --set optim.lr=1e30 "
                                                      "--set optim.projector_lr=1e30 --set schedule.name=constant "
                                                      "--set schedule.warmup_ratio=0 --set checkpoint.every_steps=1 "
                                                      "--set checkpoint.keep_last=1"),
                                   &log);
  EXPECT_NE(rc, 0) << log;
  EXPECT_FALSE(fs::exists(run + "/adapter")) << log;
  // Steps 1..k-1 were logged with a finite loss; step k is the one that blew up.
  const auto l = losses(run);
  ASSERT_FALSE(l.empty()) << log;
  ASSERT_LT(l.size(), 20u) << log;
  for (double v : l) EXPECT_TRUE(std::isfinite(v));
  const auto bad_step = l.size() + 1;
  const auto good = fmt::format("{}/checkpoints/step-{:07}", run, l.size());
  EXPECT_THAT(log, HasSubstr(fmt::format("step {}: loss is", bad_step)));
  EXPECT_THAT(log, HasSubstr("last good checkpoint is " + good));
  EXPECT_TRUE(fs::exists(good + "/state.json"));
}

// train.bf16: frozen weights run in bf16 (oneDNN GEMMs) while the trainable LoRA and projector
// tensors stay fp32 masters; the adapter written is fp32 and the loss still falls.
TEST_F(TrainerTest, Bf16FrozenWeightsKeepFp32MastersAndLearn) {
  const auto run = dir + "/bf16";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set train.bf16=true --set train.max_steps=40 "
                                                 "--set checkpoint.every_steps=0"),
                              &log),
            0)
      << log;
  const auto l = losses(run);
  ASSERT_EQ(l.size(), 40u);
  EXPECT_LT(mean(l, l.size() - 10, l.size()), 0.5 * mean(l, 0, 5));
  auto adapter = weights::SafetensorsFile::open(run + "/adapter/adapter_model.safetensors");
  for (const auto& [name, info] : adapter->tensors()) EXPECT_EQ(info.dtype, "F32") << name;
}

// train.bf16_lora: the LoRA branch's products on the bf16 GEMM too. B starts at zero, so the first
// step's loss is the plain bf16 run's exactly; after that the losses follow within bf16 rounding of
// the branch's gradients (the fp32 masters and the saved adapter unchanged in kind).
TEST_F(TrainerTest, Bf16LoraProductsTrainBesideTheFp32Branch) {
  const std::string steps = "--set train.bf16=true --set train.max_steps=6 --set checkpoint.every_steps=0 "
                            "--set eval.enabled=false";
  const auto plain = dir + "/bf16-plain", branch = dir + "/bf16-lora";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(plain, steps), &log), 0) << log;
  ASSERT_EQ(test::run_command(train_command(branch, steps + " --set train.bf16_lora=true"), &log), 0) << log;
  const auto a = losses(plain), b = losses(branch);
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 6u);
  EXPECT_EQ(a[0], b[0]) << "B = 0: the branch adds nothing to the first forward";
  bool moved = false;
  for (size_t i = 1; i < a.size(); ++i) {
    moved = moved || a[i] != b[i];
    EXPECT_NEAR(b[i], a[i], 0.02 * a[i]) << "step " << i + 1;
  }
  EXPECT_TRUE(moved) << "train.bf16_lora did not reach the branch";
  auto adapter = weights::SafetensorsFile::open(branch + "/adapter/adapter_model.safetensors");
  for (const auto& [name, info] : adapter->tensors()) EXPECT_EQ(info.dtype, "F32") << name;
  EXPECT_THAT(test::read_file(branch + "/config.yaml"), HasSubstr("bf16_lora: true"));
}

// A train.bf16 run on a bf16 checkpoint is scored in the dtypes it trained in: open_run (motif
// eval/score/rank/serve --run) gives every tensor the training session's dtype — the frozen
// linears bf16, norms and embeddings fp32 (fp32 activations), the trained projector an fp32 master
// holding the saved values bit for bit (not rounded into the checkpoint's bf16).
TEST_F(TrainerTest, ABf16RunIsScoredInTheDtypesItTrainedIn) {
  const auto run = dir + "/bf16-weights";
  std::string log;
  ASSERT_EQ(test::run_command(train_command(run, "--set model.dtype=bf16 --set train.bf16=true --set train.max_steps=3 "
                                                 "--set checkpoint.every_steps=0"),
                              &log),
            0)
      << log;
  auto training = open_session(load_train_config(run + "/config.yaml"));
  select_trainable(training);
  auto scoring = open_run(run);
  auto trained_params = training.model->named_parameters(/*recurse=*/true);
  int64_t bf16_linears = 0;
  for (const auto& item : scoring.model->named_parameters(/*recurse=*/true)) {
    const auto* trained = trained_params.find(item.key());
    ASSERT_NE(trained, nullptr) << item.key();
    EXPECT_EQ(item.value().scalar_type(), trained->scalar_type()) << item.key();
    bf16_linears += item.value().scalar_type() == at::kBFloat16;
  }
  EXPECT_GT(bf16_linears, 0) << "train.bf16 keeps the frozen linears in bf16";
  auto saved = weights::SafetensorsFile::open(run + "/trainable.safetensors");
  auto params = scoring.model->named_parameters(/*recurse=*/true);
  int64_t projector = 0;
  for (const auto& [name, info] : saved->tensors()) {
    if (name.rfind("multi_modal_projector.", 0) != 0) continue;
    ASSERT_EQ(info.dtype, "F32") << name;
    EXPECT_EQ(params[name].scalar_type(), at::kFloat) << name;
    EXPECT_TRUE(at::equal(params[name], saved->tensor(name))) << name << ": the trained values, unrounded";
    ++projector;
  }
  EXPECT_GT(projector, 0) << "the run trained the projector";
}

}  // namespace
}  // namespace motif::train
