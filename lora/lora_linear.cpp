#include "lora/lora_linear.h"

#include <cmath>

#include <torch/torch.h>

#include "common/error.h"
#include "kernels/blas_threads.h"
#include "kernels/dropout.h"
#include "kernels/fp32_gemm.h"
#include "kernels/fused_or_reference.h"

namespace motif::lora {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// What the bf16 GEMM (kernels/blas_gemm.h) multiplies when `factor` is bf16: the fp32 operand
// rounded to bf16, both widened to fp32 exactly (a product of two bf16 values is exact in fp32).
at::Tensor as_multiplied(const at::Tensor& x, const at::Tensor& factor) {
  return factor.scalar_type() == at::kBFloat16 ? x.to(at::kBFloat16).to(at::kFloat) : x;
}

at::Tensor widened(const at::Tensor& factor) { return factor.to(at::kFloat); }

// y [N, out] += s · (x [N, in] · Aᵀ) · Bᵀ in place, every GEMM skinny (one side is r): on one
// OpenBLAS thread, or on oneDNN (kernels/fp32_gemm.h). Backward is autograd's own mm/addmm backward for these layouts (torch 1.13
// mm_mat1_backward / mm_mat2_backward: A and B enter transposed, so their gradients are computed
// as gradᵀ·input), so the numbers are those of the plain ATen graph.
struct LoraAddFunction : public torch::autograd::Function<LoraAddFunction> {
  static at::Tensor forward(AutogradContext* ctx, at::Tensor y, const at::Tensor& x, const at::Tensor& a,
                            const at::Tensor& b, double scaling) {
    SkinnyGemmScope skinny;
    // Aᵀ copied row-major [in, r]: oneDNN runs x·Aᵀ on a narrow transposed operand at ~70% of the
    // plain product's speed (kernels/shared_input_product.cpp); the copy costs a tenth of that.
    auto xa = fp32_mm(x, a.t().contiguous());                                     // [N, r]
    fp32_mm_out(y, xa, b.t(), static_cast<float>(scaling), /*beta=*/1.0f);         // += s·[N, r]·[r, out]
    ctx->mark_dirty({y});
    ctx->save_for_backward({x, a, b, xa});
    ctx->saved_data["scaling"] = scaling;
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x = saved[0], &a = saved[1], &b = saved[2], &xa = saved[3];
    const double scaling = ctx->saved_data["scaling"].toDouble();
    const auto& dy = grads[0];                           // [N, out]
    SkinnyGemmScope skinny;
    at::Tensor dx, da, db;
    if (ctx->needs_input_grad(3)) db = fp32_mm(dy.t(), xa) * scaling;       // [out, r]
    if (ctx->needs_input_grad(1) || ctx->needs_input_grad(2)) {
      const auto dxa = fp32_mm(dy, b) * scaling;                            // [N, r]
      if (ctx->needs_input_grad(2)) da = fp32_mm(dxa.t(), x);               // [r, in]
      if (ctx->needs_input_grad(1)) dx = fp32_mm(dxa, a);                   // [N, in]
    }
    return {dy, dx, da, db, at::Tensor()};
  }
};

}  // namespace

LoraWeightImpl::LoraWeightImpl(int64_t rows, int64_t cols) {
  weight =
      register_parameter("weight", at::zeros({rows, cols}, at::TensorOptions().dtype(at::kFloat)));
}

LoraDelta::LoraDelta(
    model::LinearImpl& base, int64_t r, double scaling, double dropout, uint64_t seed)
    : scaling_(scaling), dropout_(dropout) {
  MOTIF_CHECK(base.named_children().find("lora_A") == nullptr, "this Linear already has LoRA");
  a_ = base.register_module("lora_A", std::make_shared<LoraWeightImpl>(r, base.in_features));
  b_ = base.register_module("lora_B", std::make_shared<LoraWeightImpl>(base.out_features, r));
  // kaiming_uniform_(a=√5) on [r, in]: gain √(2/(1+5)), bound = gain·√(3/in) = 1/√in.
  const double bound = 1.0 / std::sqrt(static_cast<double>(base.in_features));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  at::NoGradGuard no_grad;
  a_->weight.uniform_(-bound, bound, gen);
  set_training(base.is_training());
}

void LoraDelta::set_training(bool on) {
  a_->train(on);
  b_->train(on);
}

at::Tensor LoraDelta::branch_input(const at::Tensor& x) const {
  if (dropout_ > 0.0 && is_training()) return kernels::counter_dropout(x, dropout_, kernels::draw_dropout_key());
  return x.to(at::kFloat);
}

at::Tensor LoraDelta::forward(const at::Tensor& x) {
  const auto& a = a_->weight;
  const auto& b = b_->weight;
  const auto t = at::linear(as_multiplied(branch_input(x), a), widened(a));  // [..., r]
  auto y = at::linear(as_multiplied(t, b), widened(b)) * scaling_;          // [..., out]
  return y.to(x.scalar_type());
}

void LoraDelta::add_to(at::Tensor& y, const at::Tensor& x) {
  if (y.scalar_type() != at::kFloat || x.scalar_type() != at::kFloat || !fused(Kernel::lora_add)) {
    y.add_(forward(x));
    return;
  }
  y = LoraAddFunction::apply(y, branch_input(x), a_->weight, b_->weight, scaling_);
}

std::optional<model::LowRankFactors> LoraDelta::low_rank() const {
  if (dropout_ > 0.0 && is_training()) return std::nullopt;
  return model::LowRankFactors{a_->weight, b_->weight, scaling_};
}

at::Tensor LoraDelta::delta_weight() const {
  return at::matmul(widened(b_->weight.detach()), widened(a_->weight.detach())) * scaling_;  // [out, r]·[r, in]
}

void LoraDelta::round_factors_to_bf16() {
  c10::InferenceMode normal_tensors(false);  // parameters must not become inference tensors
  at::NoGradGuard no_grad;
  for (auto* w : {&a_->weight, &b_->weight}) {
    w->set_data(w->detach().to(at::kBFloat16));
    w->set_requires_grad(false);
  }
}

}  // namespace motif::lora
