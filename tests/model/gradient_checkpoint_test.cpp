// Per-decoder-layer gradient checkpointing recomputes in backward: loss and every LoRA/projector
// gradient must equal the plain backward — with LoRA dropout on as well (the recompute must see the
// forward's masks).
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <optional>

#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "lora/lora_config.h"
#include "tests/support/tiny_llava.h"

namespace motif::lora {
namespace {

std::vector<std::pair<std::string, at::Tensor>> grads_with(bool checkpoint_layers, at::Tensor* loss_out,
                                                           double dropout = 0.0) {
  auto model = test_util::load_tiny();
  std::optional<Adapter> adapter;
  if (dropout == 0.0) {
    adapter = load_adapter(test_util::peft_fixture_folder("ckpt"), model);
  } else {
    LoraConfig config;
    config.lora_dropout = dropout;
    adapter = inject_lora(model, config, /*seed=*/3);
    at::NoGradGuard no_grad;
    at::manual_seed(5);
    for (auto& l : adapter->layers()) l.delta->lora_B().normal_(0.0, 0.02);
    adapter->set_training(true);
    at::manual_seed(11);
  }
  auto named = named_trainable_parameters(model, *adapter);
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.checkpoint_layers = checkpoint_layers;
  auto out = model->forward(test_util::tiny_inputs(), opts);
  out.loss.backward();
  *loss_out = out.loss.detach();
  std::vector<std::pair<std::string, at::Tensor>> grads;
  for (auto& [name, t] : named) grads.emplace_back(name, t.grad().clone());
  return grads;
}

TEST(GradientCheckpointing, EqualsPlainBackward) {
  at::Tensor plain_loss, ckpt_loss;
  const auto plain = grads_with(false, &plain_loss);
  const auto ckpt = grads_with(true, &ckpt_loss);
  ASSERT_EQ(plain.size(), ckpt.size());
  ASSERT_EQ(plain.size(), 32u);  // 28 LoRA tensors + 4 projector tensors
  EXPECT_TRUE(test::all_close("loss", ckpt_loss, plain_loss, 1e-7));
  for (size_t i = 0; i < plain.size(); ++i) {
    ASSERT_EQ(plain[i].first, ckpt[i].first);
    EXPECT_GT(plain[i].second.abs().max().item<double>(), 0.0) << plain[i].first;
    EXPECT_TRUE(test::rel_close(plain[i].first, ckpt[i].second, plain[i].second, 1e-6));
  }
}

TEST(GradientCheckpointing, RecomputesWithTheForwardsDropoutMasks) {
  at::Tensor plain_loss, ckpt_loss;
  const auto plain = grads_with(false, &plain_loss, /*dropout=*/0.5);
  const auto after_plain = at::detail::getDefaultCPUGenerator().get_state();
  const auto ckpt = grads_with(true, &ckpt_loss, /*dropout=*/0.5);
  const auto after_ckpt = at::detail::getDefaultCPUGenerator().get_state();
  ASSERT_EQ(plain.size(), ckpt.size());
  EXPECT_TRUE(test::all_close("loss", ckpt_loss, plain_loss, 1e-7));
  for (size_t i = 0; i < plain.size(); ++i) {
    ASSERT_EQ(plain[i].first, ckpt[i].first);
    EXPECT_TRUE(test::rel_close(plain[i].first, ckpt[i].second, plain[i].second, 1e-6));
  }
  // The recompute's draws are rewound: the generator ends where the plain run's does.
  EXPECT_TRUE(torch::equal(after_plain, after_ckpt));
  // And dropout is really on: another seed gives another loss.
  at::Tensor other_loss;
  {
    auto model = test_util::load_tiny();
    LoraConfig config;
    config.lora_dropout = 0.5;
    auto adapter = inject_lora(model, config, /*seed=*/3);
    {
      at::NoGradGuard no_grad;
      at::manual_seed(5);
      for (auto& l : adapter.layers()) l.delta->lora_B().normal_(0.0, 0.02);
    }
    adapter.set_training(true);
    at::manual_seed(12);
    model::ForwardOptions opts;
    opts.full_logits = false;
    other_loss = model->forward(test_util::tiny_inputs(), opts).loss.detach();
  }
  EXPECT_GT((other_loss - plain_loss).abs().item<double>(), 1e-6);
}

}  // namespace
}  // namespace motif::lora
