// Per-decoder-layer gradient checkpointing recomputes in backward: loss and every LoRA/projector
// gradient must equal the plain backward.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "tests/support/tiny_llava.h"

namespace motif::lora {
namespace {

std::vector<std::pair<std::string, at::Tensor>> grads_with(bool checkpoint_layers, at::Tensor* loss_out) {
  auto model = test_util::load_tiny();
  auto adapter = load_adapter(test_util::peft_fixture_folder("ckpt"), model);
  auto named = named_trainable_parameters(model, adapter);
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

}  // namespace
}  // namespace motif::lora
