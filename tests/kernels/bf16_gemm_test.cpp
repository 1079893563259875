// train.bf16's products: frozen bf16 weights times fp32 activations on oneDNN's gemm_bf16bf16f32
// (kernels/fp32_gemm.h), or — on CPUs oneDNN has no bf16 GEMM for (no AVX-512) — both operands
// widened to fp32 on the fp32 GEMM. The activations are rounded to bf16 and the products
// accumulate in fp32, so on either path the result equals an fp32 product of the bf16-rounded
// operands to float rounding; a Linear (forward and dX) and q,k,v as one shared product do the
// same. Every test runs on the widened path, and on the native one where this CPU has it.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "kernels/blas_gemm.h"
#include "kernels/fp32_gemm.h"
#include "kernels/fused_or_reference.h"
#include "model/linear.h"
#include "model/shared_input_linears.h"
#include "tests/support/bf16_paths.h"
#include "tests/support/test_support.h"

namespace motif::model {
namespace {

using test::on_each_bf16_path;

at::Tensor rounded(const at::Tensor& x) { return test::rounded_to_bf16(x); }

TEST(Bf16Gemm, Fp32TimesBf16EqualsTheFp32ProductOfRoundedOperands) { on_each_bf16_path([] {
  at::manual_seed(21);
  const auto a = at::randn({37, 45});
  const auto w = at::randn({29, 45}).to(at::kBFloat16);  // a Linear's [out, in] weight
  const auto expected = rounded(a).mm(w.to(at::kFloat).t());
  const auto y = fp32_mm(a, w.t());                         // the weight as a transposed view
  EXPECT_EQ(y.scalar_type(), at::kFloat);
  EXPECT_TRUE(test::all_close("x·Wᵀ", y, expected, 1e-5));
  EXPECT_GT((y - a.mm(w.to(at::kFloat).t())).abs().max().item<double>(), 0.0) << "x was rounded to bf16";
  // Into a column block of a wider output with beta 1, and the row-major (dX = dY·W) layout.
  auto wide = at::randn({37, 40});
  const auto before = wide.clone();
  fp32_mm_out(wide.narrow(1, 3, 29), a, w.t(), 0.5f, 1.0f);
  EXPECT_TRUE(test::all_close("block", wide.narrow(1, 3, 29), before.narrow(1, 3, 29) + expected * 0.5, 1e-5));
  EXPECT_TRUE(torch::equal(wide.narrow(1, 0, 3), before.narrow(1, 0, 3)));
  const auto dy = at::randn({37, 29});
  EXPECT_TRUE(test::all_close("dY·W", fp32_mm(dy, w), rounded(dy).mm(w.to(at::kFloat)), 1e-5));
  // The reference kernel set: ATen's bf16 matmul, whose result is rounded to bf16 as well.
  ScopedKernels reference(KernelSet::without(Kernel::bf16_gemm));
  EXPECT_FALSE(bf16_gemm_kernel());
  EXPECT_TRUE(test::rel_close("ATen bf16", fp32_mm(a, w.t()), expected, 1e-2));
}); }

// A frozen bf16 weight with an fp32 bias on fp32 activations: the LinearFunction path, output and
// dX in fp32, no gradient for the weight.
TEST(Bf16Gemm, LinearWithFrozenBf16WeightOnFp32Activations) { on_each_bf16_path([] {
  at::manual_seed(22);
  Linear lin(48, 40, /*has_bias=*/true, at::TensorOptions().dtype(at::kFloat));
  {
    at::NoGradGuard no_grad;
    lin->weight.normal_(0.0, 0.5);
    lin->bias.normal_();
    lin->weight.set_data(lin->weight.to(at::kBFloat16));
  }
  lin->weight.requires_grad_(false);
  auto x = at::randn({3, 11, 48}).requires_grad_(true);
  const auto y = lin->forward(x);
  EXPECT_EQ(y.scalar_type(), at::kFloat);
  ASSERT_NE(y.grad_fn(), nullptr);
  const auto w32 = lin->weight.to(at::kFloat);
  EXPECT_TRUE(test::all_close("y", y, at::linear(rounded(x), w32, lin->bias), 1e-5));
  const auto g = at::randn(y.sizes());
  const auto dx = torch::autograd::grad({y}, {x}, {g})[0];
  EXPECT_TRUE(test::all_close("dx", dx, rounded(g).reshape({-1, 40}).mm(w32).view(x.sizes()), 1e-5));
}); }

// q, k, v with bf16 weights and fp32 LoRA as one product: equal to the separate bf16 Linears.
TEST(Bf16Gemm, SharedInputLinearsEqualTheSeparateBf16Linears) {
  if (!onednn_sgemm_loaded()) GTEST_SKIP() << "needs oneDNN's fp32 GEMM (the fused path)";
  on_each_bf16_path([] {
  at::manual_seed(23);
  std::vector<Linear> owners;
  std::vector<LinearImpl*> linears;
  for (const int64_t out : {32, 16, 16}) {
    Linear lin(48, out, /*has_bias=*/false, at::TensorOptions().dtype(at::kFloat));
    {
      at::NoGradGuard no_grad;
      lin->weight.normal_(0.0, 0.5);
      lin->weight.set_data(lin->weight.to(at::kBFloat16));
    }
    lin->weight.requires_grad_(false);
    owners.push_back(lin);
    linears.push_back(lin.get());
  }
  auto x = at::randn({2, 9, 48}).requires_grad_(true);
  const auto fused = shared_input_linears(linears, x);
  EXPECT_EQ(fused[1].data_ptr<float>(), fused[0].data_ptr<float>() + 32) << "one product";
  EXPECT_EQ(linears[1]->weight.scalar_type(), at::kBFloat16) << "packed in bf16";
  std::vector<at::Tensor> separate;
  for (auto* l : linears) separate.push_back(l->forward(x));
  at::Tensor loss_fused = at::zeros({}), loss_separate = at::zeros({});
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(test::all_close("y" + std::to_string(i), fused[i], separate[i], 1e-5));
    const auto g = at::randn(fused[i].sizes());
    loss_fused = loss_fused + (fused[i] * g).sum();
    loss_separate = loss_separate + (separate[i] * g).sum();
  }
  const auto dx = torch::autograd::grad({loss_fused}, {x})[0];
  const auto dx_ref = torch::autograd::grad({loss_separate}, {x})[0];
  EXPECT_TRUE(test::all_close("dx", dx, dx_ref, 1e-5));
  });
}

}  // namespace
}  // namespace motif::model
