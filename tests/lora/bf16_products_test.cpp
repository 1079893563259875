// Training's opt-in bf16 LoRA products (train.bf16_lora, lora::LoraDelta::set_bf16_products): the
// masters A, B stay fp32 and get fp32 gradients, but the branch's six products — x·Ãᵀ and
// (·)·B̃ᵀ forward, dyᵀ·(x·Ãᵀ), dy·B̃, (·)ᵀ·x̃ and (·)·Ã backward — multiply bf16-rounded operands
// with fp32 sums, as the bf16 GEMM does. Checked against that arithmetic written out on fp32
// tensors, on oneDNN's bf16 GEMM and widened to fp32; eval mode keeps the fp32 branch.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "lora/lora_linear.h"
#include "model/linear.h"
#include "tests/support/bf16_lora_linear.h"
#include "tests/support/bf16_paths.h"
#include "tests/support/test_support.h"

namespace motif::lora {
namespace {

using test::on_each_bf16_path;

at::Tensor rounded(const at::Tensor& x) { return test::rounded_to_bf16(x); }

using TrainingLinear = test::Bf16LoraLinear;

// A frozen bf16 Linear in -> out with a trainable LoRA r 8, scaling 2, no dropout and a random B,
// in training mode.
TrainingLinear training_bf16_linear(int64_t in, int64_t out, uint64_t seed) {
  auto l = test::bf16_lora_linear(in, out, seed);
  l.linear->train();
  return l;
}

struct Step {
  at::Tensor y, dx, da, db;
};

// y = linear(x) and the gradients of Σ y·g.
Step step(TrainingLinear& l, const at::Tensor& x0, const at::Tensor& g) {
  for (auto* w : {&l.delta->lora_A(), &l.delta->lora_B()}) {
    auto t = *w;
    t.mutable_grad() = at::Tensor();
  }
  auto x = x0.clone().requires_grad_(true);
  auto y = l.linear->forward(x);
  (y * g).sum().backward();
  return {y.detach(), x.grad(), l.delta->lora_A().grad(), l.delta->lora_B().grad()};
}

// The arithmetic the bf16 products stand for, on fp32 tensors: each operand rounded to bf16 where
// the branch rounds it, every product and sum in fp32.
Step expected_step(const TrainingLinear& l, const at::Tensor& x0, const at::Tensor& g) {
  const double s = l.delta->scaling();
  const auto w = l.linear->weight.to(at::kFloat);
  const auto a = rounded(l.delta->lora_A().detach()), b = rounded(l.delta->lora_B().detach());
  const auto x = rounded(x0.reshape({-1, x0.size(-1)}));             // [N, in]
  const auto dy = rounded(g.reshape({-1, g.size(-1)}));              // [N, out]
  const auto xa = rounded(at::mm(x, a.t()));                         // [N, r]
  const auto y = at::mm(x, w.t()) + at::mm(xa, b.t()) * s;
  const auto dxa = rounded(at::mm(dy, b) * s);                       // [N, r]
  const auto dx = at::mm(dy, w) + at::mm(dxa, a);
  return {y.view(g.sizes()), dx.view(x0.sizes()), at::mm(dxa.t(), x), at::mm(dy.t(), xa) * s};
}

TEST(Bf16LoraProducts, ForwardAndBackwardMultiplyTheRoundedOperands) { on_each_bf16_path([] {
  at::manual_seed(41);
  auto l = training_bf16_linear(48, 40, 6);
  const auto x = at::randn({3, 11, 48}), g = at::randn({3, 11, 40});
  const auto fp32_branch = step(l, x, g);
  l.delta->set_bf16_products(true);
  const auto bf16 = step(l, x, g);
  const auto expected = expected_step(l, x, g);
  EXPECT_TRUE(test::all_close("y", bf16.y, expected.y, 1e-5));
  EXPECT_TRUE(test::all_close("dx", bf16.dx, expected.dx, 1e-5));
  EXPECT_TRUE(test::all_close("dA", bf16.da, expected.da, 1e-5));
  EXPECT_TRUE(test::all_close("dB", bf16.db, expected.db, 1e-5));
  EXPECT_EQ(bf16.da.scalar_type(), at::kFloat) << "fp32 gradients for the fp32 masters";
  EXPECT_EQ(l.delta->lora_A().scalar_type(), at::kFloat);
  // Not the fp32 branch's gradients, but within bf16 rounding of them (2^-8 relative per operand).
  for (const auto& [name, got, fp32] : {std::tuple{"dA", bf16.da, fp32_branch.da}, {"dB", bf16.db, fp32_branch.db}}) {
    const double moved = (got - fp32).abs().max().item<double>();
    EXPECT_GT(moved, 0.0) << name << ": the bf16 products were not used";
    EXPECT_LT(moved, 6 * std::ldexp(1.0, -8) * fp32.abs().max().item<double>()) << name;
  }
}); }

// The kernel set does not change them: without the lora_add kernel the same products run.
TEST(Bf16LoraProducts, TheReferenceKernelSetRunsTheSameProducts) {
  at::manual_seed(42);
  auto l = training_bf16_linear(32, 24, 7);
  l.delta->set_bf16_products(true);
  const auto x = at::randn({2, 5, 32}), g = at::randn({2, 5, 24});
  const auto fused = step(l, x, g);
  ScopedKernels reference(KernelSet::without(Kernel::lora_add));
  const auto plain = step(l, x, g);
  EXPECT_TRUE(at::equal(fused.y, plain.y));
  EXPECT_TRUE(at::equal(fused.da, plain.da));
}

// Eval mode scores with the fp32 branch, the numbers the saved adapter gives; training mode keeps
// the branch out of the fused shared-input product (where its products would be fp32).
TEST(Bf16LoraProducts, EvalModeKeepsTheFp32Branch) {
  at::manual_seed(43);
  auto l = training_bf16_linear(32, 24, 8);
  const auto x = at::randn({4, 32});
  l.linear->eval();
  at::NoGradGuard no_grad;
  const auto fp32_branch = l.linear->forward(x);
  l.delta->set_bf16_products(true);
  EXPECT_TRUE(at::equal(l.linear->forward(x), fp32_branch));
  EXPECT_TRUE(l.delta->low_rank().has_value()) << "eval: the fused products may take the fp32 factors";
  l.linear->train();
  EXPECT_FALSE(l.delta->low_rank().has_value()) << "training: the bf16 products stay in the branch";
  EXPECT_FALSE(at::equal(l.linear->forward(x), fp32_branch));
}

}  // namespace
}  // namespace motif::lora
