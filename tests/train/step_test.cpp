// The training step defined once (train/step.h) and the run's optimizer (train/optimizer.h): the
// answer loss is the weighted cross-entropy at the answer positions, groups give the pairs path's
// loss and gradients, and AdamW runs in LLaVA's two parameter groups with clipping.
#include <gmock/gmock.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>

#include <fmt/format.h>
#include <torch/torch.h>

#include "common/error.h"
#include "data/pair_stream.h"
#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"
#include "tests/support/tiny_session.h"
#include "train/group_batch.h"
#include "train/optimizer.h"
#include "train/session.h"
#include "train/step.h"
#include "train/train_config.h"

namespace motif::train {
namespace {

namespace fs = std::filesystem;

using test::first_groups;
using test::take_grads;
using test::tiny_session;

TEST(TrainingStep, AnswerLossIsTheWeightedCrossEntropyAndGroupsEqualPairs) {
  ASSERT_FALSE(test::SynthShards::path().empty());
  auto s = tiny_session({"train.positive_weight=1.5"});
  s.model->eval();  // no dropout: both paths must see the same function
  const auto groups = first_groups(2);
  ASSERT_EQ(groups.size(), 2u);
  std::vector<Example> flat;
  for (const auto& g : groups) flat.insert(flat.end(), g.begin(), g.end());
  const auto settings = loss_settings(s.config, *s.builder);
  EXPECT_EQ(settings.positive_weight, 1.5);

  const auto batch = s.builder->build(flat);
  bool tower_done = false;
  const auto pairs = forward_and_loss(*s.model, batch, settings, [&] { tower_done = true; });
  EXPECT_TRUE(tower_done);
  // The reference: Σ w·CE / Σ w over the answer logits, w = 1.5 for positives.
  const auto targets = at::where(batch.answer_labels == 1, s.builder->digit_id(1), s.builder->digit_id(0));
  const auto per_pair = at::cross_entropy_loss(pairs.answer_logits.detach(), targets, {}, at::Reduction::None);
  const auto w = at::where(batch.answer_labels == 1, 1.5, 1.0).to(at::kFloat);
  EXPECT_NEAR(pairs.loss.item<double>(), ((per_pair * w).sum() / w.sum()).item<double>(), 1e-6);
  EXPECT_GT(batch.answer_labels.sum().item<int64_t>(), 0);  // the weight matters here
  EXPECT_GT(std::abs(pairs.loss.item<double>() - per_pair.mean().item<double>()), 1e-6);
  pairs.loss.backward();
  const auto pair_grads = take_grads(s);

  const auto gb = build_group_batch(*s.builder, groups);
  const auto grouped = forward_and_loss(*s.model, gb, settings);
  EXPECT_TRUE(test::all_close("answer logits", grouped.answer_logits.detach(), pairs.answer_logits.detach(), 1e-5));
  EXPECT_NEAR(grouped.loss.item<double>(), pairs.loss.item<double>(), 1e-5);
  grouped.loss.backward();
  const auto group_grads = take_grads(s);
  ASSERT_EQ(group_grads.size(), pair_grads.size());
  for (size_t i = 0; i < pair_grads.size(); ++i) {
    ASSERT_TRUE(pair_grads[i].defined() && group_grads[i].defined()) << s.trainable[i].first;
    EXPECT_TRUE(test::all_close(s.trainable[i].first, group_grads[i], pair_grads[i], 1e-5));
  }

  auto llava = settings;
  llava.mode = LossMode::kLlava;
  EXPECT_THROW(forward_and_loss(*s.model, gb, llava), motif::Error);  // groups: the answer loss only
  const auto lm = forward_and_loss(*s.model, batch, llava);
  EXPECT_FALSE(lm.answer_logits.defined());
  EXPECT_TRUE(std::isfinite(lm.loss.item<double>()));
}

TEST(TrainingOptimizer, TwoParameterGroupsScheduledTogetherAndClipped) {
  ASSERT_FALSE(test::SynthShards::path().empty());
  auto s = tiny_session({"optim.lr=0.01", "optim.projector_lr=0.002", "optim.max_grad_norm=0.5"});
  TrainingOptimizer opt(s, s.config.optim);
  EXPECT_DOUBLE_EQ(opt.lr(), 0.01);
  opt.set_lr_multiplier(0.5);
  EXPECT_DOUBLE_EQ(opt.lr(), 0.005);
  // Gradients of norm 2 overall: step() reports the norm before clipping and moves every tensor.
  std::vector<at::Tensor> before;
  int64_t count = 0;
  for (auto& [name, t] : s.trainable) count += t.numel();
  for (auto& [name, t] : s.trainable) {
    t.mutable_grad() = at::full_like(t, 2.0 / std::sqrt(static_cast<double>(count)));
    before.push_back(t.detach().clone());
  }
  EXPECT_NEAR(opt.step(), 2.0, 1e-4);
  for (size_t i = 0; i < before.size(); ++i) {
    const auto& [name, t] = s.trainable[i];
    const double moved = (t.detach() - before[i]).abs().max().item<double>();
    // AdamW's first step moves each element by about its group's lr (sign of the gradient).
    const double lr = name.rfind("multi_modal_projector.", 0) == 0 ? 0.001 : 0.005;
    EXPECT_NEAR(moved, lr, lr * 0.01) << name;
    EXPECT_FALSE(t.grad().defined() && t.grad().abs().sum().item<double>() > 0) << name << ": zeroed";
  }
}

// A disk that fills while the optimizer state is written (a file size limit at several offsets in
// it, as ulimit -f sets one): save throws motif::Error naming the file, every time. PyTorch's zip
// writer must not see the failure: an error inside it unwinds into its destructor, which writes
// again and aborts the process (terminate, LibTorch 1.13).
TEST(TrainingOptimizer, ASaveOnAFullDiskIsAnErrorWhereverTheDiskFills) {
  ASSERT_FALSE(test::SynthShards::path().empty());
  auto s = tiny_session({});
  TrainingOptimizer opt(s, s.config.optim);
  for (auto& [name, t] : s.trainable) t.mutable_grad() = at::ones_like(t);
  opt.step();  // AdamW's moments exist from the first step on
  const auto dir = test::temp_dir("optimizer_full_disk");
  opt.save(dir + "/whole.pt");
  const auto size = static_cast<int64_t>(fs::file_size(dir + "/whole.pt"));
  ASSERT_GT(size, 4096);
  for (const int64_t limit : {int64_t{0}, int64_t{100}, int64_t{4096}, size / 3, size / 2, size - 64}) {
    const auto path = fmt::format("{}/limit-{}.pt", dir, limit);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {  // exit 0: motif::Error naming the file; anything else is a failure
      std::signal(SIGXFSZ, SIG_IGN);
      const rlimit r{static_cast<rlim_t>(limit), static_cast<rlim_t>(limit)};
      setrlimit(RLIMIT_FSIZE, &r);
      try {
        opt.save(path);
      } catch (const motif::Error& e) {
        _exit(std::string(e.what()).find(path) != std::string::npos ? 0 : 5);
      } catch (...) {
        _exit(3);
      }
      _exit(4);  // no error at all
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status)) << "limit " << limit << " of " << size << " bytes: killed by signal "
                                   << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    if (WIFEXITED(status)) {
      EXPECT_EQ(WEXITSTATUS(status), 0) << "limit " << limit << " of " << size << " bytes";
    }
  }
}

}  // namespace
}  // namespace motif::train
