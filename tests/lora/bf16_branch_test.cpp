// Scoring's opt-in bf16 LoRA branch (lora::LoraDelta::round_factors_to_bf16, train::score_with_bf16_lora):
// A and B rounded to bf16 once, then y = x̃·Wᵀ + s·(round(x̃·Ãᵀ))·B̃ᵀ with x̃ the input rounded to bf16,
// products and sums in fp32 — what the bf16 GEMM computes. Every path that runs the branch (the
// LoRA add kernel on o_proj/down_proj, the shared q,k,v / gate,up product, the reference
// composition) gives that result to float rounding, on oneDNN's bf16 GEMM and widened to fp32.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "kernels/blas_gemm.h"
#include "kernels/fused_or_reference.h"
#include "lora/lora_linear.h"
#include "model/linear.h"
#include "model/shared_input_linears.h"
#include "tests/support/bf16_lora_linear.h"
#include "tests/support/bf16_paths.h"
#include "tests/support/test_support.h"

namespace motif::lora {
namespace {

using test::on_each_bf16_path;

at::Tensor rounded(const at::Tensor& x) { return test::rounded_to_bf16(x); }

using FrozenLinear = test::Bf16LoraLinear;

// A frozen bf16 Linear in -> out with LoRA r 8, scaling 2 and a random B, in eval mode.
FrozenLinear frozen_bf16_linear(int64_t in, int64_t out, uint64_t seed) { return test::bf16_lora_linear(in, out, seed); }

// What the bf16 GEMM computes for the Linear after rounding (x̃ = round(x)).
at::Tensor expected_output(const FrozenLinear& l, const at::Tensor& x) {
  const auto w = l.linear->weight.to(at::kFloat), a = l.delta->lora_A().to(at::kFloat),
             b = l.delta->lora_B().to(at::kFloat);
  const auto t = at::linear(rounded(x), a);                                 // [..., r]
  return at::linear(rounded(x), w) + at::linear(rounded(t), b) * l.delta->scaling();
}

TEST(Bf16LoraBranch, RoundingFreezesTheFactorsInBf16) {
  auto l = frozen_bf16_linear(48, 40, 3);
  const auto a32 = l.delta->lora_A().clone(), b32 = l.delta->lora_B().clone();
  ASSERT_TRUE(l.delta->lora_A().requires_grad());
  l.delta->round_factors_to_bf16();
  EXPECT_TRUE(l.delta->factors_in_bf16());
  for (const auto* w : {&l.delta->lora_A(), &l.delta->lora_B()}) {
    EXPECT_EQ(w->scalar_type(), at::kBFloat16);
    EXPECT_FALSE(w->requires_grad()) << "a rounded branch does not train";
  }
  EXPECT_TRUE(at::equal(l.delta->lora_A(), a32.to(at::kBFloat16)));
  EXPECT_TRUE(at::equal(l.delta->lora_B(), b32.to(at::kBFloat16)));
  // The module's registered parameters are the rounded tensors (what the session holds).
  const auto params = l.linear->named_parameters(/*recurse=*/true);
  EXPECT_EQ(params["lora_A.weight"].scalar_type(), at::kBFloat16);
  // merge's delta weight: s·B̃·Ã in fp32.
  const auto dw = l.delta->delta_weight();
  EXPECT_EQ(dw.scalar_type(), at::kFloat);
  EXPECT_TRUE(test::all_close("s·B·A", dw, at::matmul(rounded(b32), rounded(a32)) * 2.0, 1e-6));
}

TEST(Bf16LoraBranch, LoraAddAndReferenceComputeTheRoundedProducts) { on_each_bf16_path([] {
  at::manual_seed(31);
  auto l = frozen_bf16_linear(48, 40, 4);
  const auto x = at::randn({3, 11, 48});
  at::NoGradGuard no_grad;
  const auto fp32_branch = l.linear->forward(x);
  l.delta->round_factors_to_bf16();
  const auto expected = expected_output(l, x);
  const auto fused = l.linear->forward(x);  // the lora_add kernel
  EXPECT_TRUE(test::all_close("lora_add", fused, expected, 1e-5));
  {
    ScopedKernels reference(KernelSet::without(Kernel::lora_add));  // LoraDelta::forward
    EXPECT_TRUE(test::all_close("reference", l.linear->forward(x), expected, 1e-5));
  }
  // Not the fp32 branch's numbers, but within bf16 rounding of the branch (2^-8 relative).
  const auto branch = fp32_branch - at::linear(rounded(x), l.linear->weight.to(at::kFloat));
  const double moved = (fused - fp32_branch).abs().max().item<double>();
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(moved, 3 * std::ldexp(1.0, -8) * branch.abs().max().item<double>());
}); }

TEST(Bf16LoraBranch, SharedInputProductComputesTheRoundedProducts) {
  if (!onednn_sgemm_loaded()) GTEST_SKIP() << "needs oneDNN's fp32 GEMM (the fused path)";
  on_each_bf16_path([] {
    at::manual_seed(32);
    std::vector<FrozenLinear> owners;
    std::vector<model::LinearImpl*> linears;
    for (const int64_t out : {32, 16, 16}) {
      owners.push_back(frozen_bf16_linear(48, out, 5 + owners.size()));
      owners.back().delta->round_factors_to_bf16();
      linears.push_back(owners.back().linear.get());
    }
    const auto x = at::randn({2, 9, 48});
    at::NoGradGuard no_grad;
    const auto parts = model::shared_input_linears(linears, x);
    ASSERT_EQ(parts.size(), 3u);
    EXPECT_EQ(parts[1].data_ptr<float>(), parts[0].data_ptr<float>() + 32) << "one product";
    for (size_t i = 0; i < parts.size(); ++i) {
      EXPECT_TRUE(test::all_close("y" + std::to_string(i), parts[i], expected_output(owners[i], x), 1e-5));
    }
  });
}

}  // namespace
}  // namespace motif::lora
