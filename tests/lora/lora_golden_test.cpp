// LoRA against PEFT 0.10 goldens (hf-tiny golden_lora.safetensors): logits (atol 1e-4, real
// positions), loss and every gradient (rtol 1e-4), one torch::optim::AdamW step (atol 1e-6),
// plus the behaviour rules: B = 0 is the base model exactly, merged == unmerged, only LoRA +
// projector require grad.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "kernels/fused_or_reference.h"
#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "tests/support/tiny_llava.h"

namespace motif::lora {
namespace {
using test_util::real_rows;

struct LoraGolden : ::testing::Test {
  model::Llava model = test_util::load_tiny();
  std::shared_ptr<weights::SafetensorsFile> gold =
      test_util::open_fixture("hf-tiny/golden_lora.safetensors");
  at::Tensor mask =
      test_util::open_fixture("hf-tiny/golden.safetensors")->tensor("merged_attention_mask");
  model::LlavaInputs in = test_util::tiny_inputs();
};

TEST_F(LoraGolden, LogitsLossAndGradientsMatchPeft) {
  auto adapter = load_adapter(test_util::peft_fixture_folder("golden"), model);
  EXPECT_EQ(adapter.layers().size(), 14u);  // 2 layers × 7 targets, CLIP untouched
  EXPECT_DOUBLE_EQ(adapter.config().scaling(), 2.0);
  auto named = named_trainable_parameters(model, adapter);
  ASSERT_EQ(named.size(), 28u + 4u);
  auto out = model->forward(in, {});
  EXPECT_TRUE(torch::equal(out.merged.attention_mask, mask));
  EXPECT_TRUE(test::all_close("logits",
                              real_rows(out.logits.detach(), mask),
                              real_rows(gold->tensor("logits"), mask),
                              1e-4));
  EXPECT_TRUE(test::rel_close("loss", out.loss.detach(), gold->tensor("loss"), 1e-4));
  out.loss.backward();
  for (const auto& [name, p] : named) {
    ASSERT_TRUE(p.grad().defined()) << name;
    EXPECT_TRUE(test::rel_close("grad." + name, p.grad(), gold->tensor("grad." + name), 1e-4));
  }
}

class LoraAdamW : public LoraGolden, public ::testing::WithParamInterface<double> {};

// On the BLAS engine, ATen's attention for the tower and ATen's SiLU·up, the graph the goldens'
// 1e-6 bound was found on. AdamW's first step is lr·g/(|g| + eps): where |g| is a few eps
// (down_proj.lora_A: 1.7e-7 in a tensor up to 0.19), another rounding of the gradient (oneDNN's:
// 4e-9, i.e. 2e-8 of the tensor's scale; LoraGolden's gradient check holds it to 1e-4) moves the
// step by 1.4e-6 (the fused silu_mul's, alone, by 1.6e-6; the fused softmax's stays within 1e-6).
// The gradients on the fused kernels are checked in LoraGolden.LogitsLossAndGradientsMatchPeft.
TEST_P(LoraAdamW, OneStepMatchesTorchAdamW) {
  ScopedKernels blas(KernelSet::without({Kernel::onednn_gemm, Kernel::vision_attention, Kernel::silu_mul}));
  const double wd = GetParam();
  auto adapter = load_adapter(test_util::peft_fixture_folder("adamw"), model);
  auto named = named_trainable_parameters(model, adapter);
  std::vector<at::Tensor> params;
  for (auto& item : named) params.push_back(item.second);
  torch::optim::AdamW opt(
      params, torch::optim::AdamWOptions(1e-3).betas({0.9, 0.999}).eps(1e-8).weight_decay(wd));
  opt.zero_grad();
  model->forward(in, {}).loss.backward();
  opt.step();
  const std::string prefix = wd == 0.0 ? "adamw_wd0.param." : "adamw_wd0.01.param.";
  for (const auto& [name, p] : named) {
    EXPECT_TRUE(test::all_close(prefix + name, p.detach(), gold->tensor(prefix + name), 1e-6));
  }
}

INSTANTIATE_TEST_SUITE_P(WeightDecay, LoraAdamW, ::testing::Values(0.0, 0.01));

TEST_F(LoraGolden, FreshInjectionWithZeroBEqualsBaseExactly) {
  at::NoGradGuard no_grad;
  auto base = model->forward(in, {}).logits;
  LoraConfig config;
  config.r = 4;
  config.lora_alpha = 16;
  auto adapter = inject_lora(model, config, /*seed=*/7);
  for (const auto& l : adapter.layers()) {
    EXPECT_TRUE(l.delta->lora_B().eq(0).all().item<bool>()) << l.module;
    const double bound = 1.0 / std::sqrt(static_cast<double>(l.base->in_features));
    EXPECT_LE(l.delta->lora_A().abs().max().item<double>(), bound) << l.module;
    EXPECT_GT(l.delta->lora_A().abs().max().item<double>(), 0.5 * bound) << l.module;
  }
  EXPECT_TRUE(torch::equal(model->forward(in, {}).logits, base));
}

TEST_F(LoraGolden, InitIsDeterministicFromTheSeed) {
  auto a = inject_lora(model, {}, /*seed=*/3);
  auto first = a.named_parameters().front().second.clone();
  a.unload();
  auto b = inject_lora(model, {}, /*seed=*/3);
  EXPECT_TRUE(torch::equal(b.named_parameters().front().second, first));
  b.unload();
  auto c = inject_lora(model, {}, /*seed=*/4);
  EXPECT_FALSE(torch::equal(c.named_parameters().front().second, first));
}

TEST_F(LoraGolden, MergedEqualsUnmerged) {
  at::NoGradGuard no_grad;
  auto adapter = load_adapter(test_util::peft_fixture_folder("merge"), model);
  auto params = model->named_parameters();
  const auto* q = params.find("language_model.model.layers.0.self_attn.q_proj.weight");
  ASSERT_NE(q, nullptr);
  const auto w0 = q->clone();
  auto unmerged = model->forward(in, {}).logits;
  adapter.merge();
  EXPECT_TRUE(adapter.merged());
  EXPECT_FALSE(torch::equal(*q, w0));
  auto merged = model->forward(in, {}).logits;
  EXPECT_TRUE(
      test::all_close("merged logits", real_rows(merged, mask), real_rows(unmerged, mask), 1e-5));
  adapter.merge();  // idempotent
  EXPECT_TRUE(test::all_close("merged twice",
                              real_rows(model->forward(in, {}).logits, mask),
                              real_rows(unmerged, mask),
                              1e-5));
  adapter.unmerge();
  EXPECT_FALSE(adapter.merged());
  EXPECT_TRUE(test::all_close("unmerged W", *q, w0, 1e-6));
  EXPECT_TRUE(test::all_close("unmerged logits",
                              real_rows(model->forward(in, {}).logits, mask),
                              real_rows(unmerged, mask),
                              1e-5));
  adapter.merge_and_unload();
  for (const auto& item : model->named_parameters()) {
    EXPECT_EQ(item.key().find("lora_"), std::string::npos) << item.key();
  }
  EXPECT_TRUE(test::all_close("unloaded logits",
                              real_rows(model->forward(in, {}).logits, mask),
                              real_rows(unmerged, mask),
                              1e-5));
}

TEST_F(LoraGolden, OnlyLoraAndProjectorRequireGrad) {
  auto adapter = inject_lora(model, {}, /*seed=*/0);
  auto params = trainable_parameters(model, adapter);
  EXPECT_EQ(params.size(), 28u + 4u);
  size_t trainable = 0;
  for (const auto& item : model->named_parameters()) {
    const auto& n = item.key();
    const bool expected = n.find(".lora_A.") != std::string::npos ||
                          n.find(".lora_B.") != std::string::npos ||
                          n.rfind("multi_modal_projector.", 0) == 0;
    EXPECT_EQ(item.value().requires_grad(), expected) << n;
    trainable += item.value().requires_grad() ? 1 : 0;
  }
  EXPECT_EQ(trainable, params.size());
  EXPECT_NE(model->named_parameters().find(
                "language_model.model.layers.0.self_attn.q_proj.lora_A.weight"),
            nullptr);
}

TEST_F(LoraGolden, Bf16BaseKeepsFp32LoraAndMatchesLoosely) {
  auto bf16 = test_util::load_tiny(at::kBFloat16);
  auto adapter = load_adapter(test_util::peft_fixture_folder("bf16"), bf16);
  for (const auto& item : adapter.named_parameters())
    EXPECT_EQ(item.second.scalar_type(), at::kFloat);
  at::NoGradGuard no_grad;
  auto out = bf16->forward(in, {});
  EXPECT_TRUE(test::all_close("bf16 logits",
                              real_rows(out.logits.to(at::kFloat), mask),
                              real_rows(gold->tensor("logits"), mask),
                              0.5));
}

TEST_F(LoraGolden, DropoutOnlyInTraining) {
  LoraConfig config;
  config.lora_dropout = 0.5;
  auto adapter = inject_lora(model, config, /*seed=*/0);
  at::NoGradGuard no_grad;
  for (auto& l : adapter.layers()) l.delta->lora_B().normal_(0.0, 0.02);
  const auto& l = adapter.layers().front();
  auto x = at::randn({3, l.base->in_features});
  adapter.set_training(false);
  EXPECT_TRUE(torch::equal(l.delta->forward(x), l.delta->forward(x)));
  adapter.set_training(true);
  EXPECT_FALSE(torch::equal(l.delta->forward(x), l.delta->forward(x)));
}

}  // namespace
}  // namespace motif::lora
