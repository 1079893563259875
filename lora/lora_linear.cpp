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
//
// bf16_products: A and B enter as their bf16 roundings, and x, x·Aᵀ, the incoming gradient and
// its product with B are each rounded to bf16 once, so all six products run on the bf16 GEMM
// (fp32 accumulation, fp32 results); the backward keeps the bf16 x and x·Aᵀ it multiplies. The
// gradients of A and B come out in fp32, for the fp32 masters.
struct LoraAddFunction : public torch::autograd::Function<LoraAddFunction> {
  static at::Tensor forward(AutogradContext* ctx, at::Tensor y, const at::Tensor& x, const at::Tensor& a,
                            const at::Tensor& b, double scaling, bool bf16_products) {
    SkinnyGemmScope skinny;
    const auto rounded = [bf16_products](const at::Tensor& t) { return bf16_products ? t.to(at::kBFloat16) : t; };
    const auto x_m = rounded(x), a_m = rounded(a), b_m = rounded(b);  // [N, in], [r, in], [out, r]
    // Aᵀ copied row-major [in, r]: oneDNN runs x·Aᵀ on a narrow transposed operand at ~70% of the
    // plain product's speed (kernels/shared_input_product.cpp); the copy costs a tenth of that.
    const auto xa = rounded(fp32_mm(x_m, a_m.t().contiguous()));                      // [N, r]
    fp32_mm_out(y, xa, b_m.t(), static_cast<float>(scaling), /*beta=*/1.0f);         // += s·[N, r]·[r, out]
    ctx->mark_dirty({y});
    ctx->save_for_backward({x_m, a_m, b_m, xa});
    ctx->saved_data["scaling"] = scaling;
    ctx->saved_data["bf16_products"] = bf16_products;
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x = saved[0], &a = saved[1], &b = saved[2], &xa = saved[3];
    const double scaling = ctx->saved_data["scaling"].toDouble();
    const bool bf16_products = ctx->saved_data["bf16_products"].toBool();
    const auto rounded = [bf16_products](const at::Tensor& t) { return bf16_products ? t.to(at::kBFloat16) : t; };
    const auto dy = rounded(grads[0]);                   // [N, out]
    SkinnyGemmScope skinny;
    at::Tensor dx, da, db;
    if (ctx->needs_input_grad(3)) db = fp32_mm(dy.t(), xa) * scaling;       // [out, r]
    if (ctx->needs_input_grad(1) || ctx->needs_input_grad(2)) {
      const auto dxa = rounded(fp32_mm(dy, b) * scaling);                   // [N, r]
      if (ctx->needs_input_grad(2)) da = fp32_mm(dxa.t(), x);               // [r, in]
      if (ctx->needs_input_grad(1)) dx = fp32_mm(dxa, a);                   // [N, in]
    }
    return {grads[0], dx, da, db, at::Tensor(), at::Tensor()};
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
  const bool fp32 = y.scalar_type() == at::kFloat && x.scalar_type() == at::kFloat;
  const bool bf16_products = bf16_products_ && is_training();
  MOTIF_CHECK(fp32 || !bf16_products, "LoRA bf16 products (train.bf16_lora) need fp32 activations; got {} into {}",
              c10::toString(x.scalar_type()), c10::toString(y.scalar_type()));
  if (!bf16_products && (!fp32 || !fused(Kernel::lora_add))) {
    y.add_(forward(x));
    return;
  }
  y = LoraAddFunction::apply(y, branch_input(x), a_->weight, b_->weight, scaling_, bf16_products);
}

std::optional<model::LowRankFactors> LoraDelta::low_rank() const {
  // Training's bf16 products stay in add_to, where they are defined.
  if ((dropout_ > 0.0 || bf16_products_) && is_training()) return std::nullopt;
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
