#include "model/linear.h"

#include <torch/torch.h>

#include "common/blas_gemm.h"
#include "common/fp32_gemm.h"
#include "model/module_util.h"

namespace motif::model {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// y = x·Wᵀ (+ b) for fp32 activations on common/fp32_gemm (oneDNN), forward and backward: dX = dY·W,
// dW = dYᵀ·X, db = Σ dY — the products autograd's linear backward computes, on the faster GEMM.
// W may be a frozen bf16 weight: then x and dY are rounded to bf16 for the products (fp32 results).
struct LinearFunction : public torch::autograd::Function<LinearFunction> {
  // x [N, in], weight [out, in], bias [out] or empty
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& weight,
                            const at::Tensor& bias) {
    auto y = at::empty({x.size(0), weight.size(0)}, x.options());  // [N, out]
    const bool has_bias = bias.numel() > 0;
    if (has_bias) y.copy_(bias.expand_as(y));
    fp32_mm_out(y, x, weight.t(), 1.0f, has_bias ? 1.0f : 0.0f);
    ctx->save_for_backward({x, weight});
    ctx->saved_data["bias"] = has_bias;
    return y;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x = saved[0], &weight = saved[1];
    const auto& dy = grads[0];  // [N, out]
    at::Tensor dx, dw, db;
    if (ctx->needs_input_grad(0)) dx = fp32_mm(dy, weight);                  // [N, in]
    if (ctx->needs_input_grad(1)) dw = fp32_mm(dy.t(), x);                   // [out, in]
    if (ctx->needs_input_grad(2) && ctx->saved_data["bias"].toBool()) db = dy.sum(0);
    return {dx, dw, db};
  }
};

}  // namespace

LinearImpl::LinearImpl(int64_t in, int64_t out, bool has_bias, const at::TensorOptions& options)
    : in_features(in), out_features(out) {
  weight = make_param(*this, "weight", {out, in}, options);
  if (has_bias) bias = make_param(*this, "bias", {out}, options);
}

at::Tensor LinearImpl::forward(const at::Tensor& x) {
  // Frozen weights may be stored in bf16 while activations are fp32 (or the reverse under
  // autocast): compute in the weight's dtype, return in the input's.
  const auto in_dtype = x.scalar_type();
  const auto rows = x.reshape({-1, in_features});                                    // [N, in]
  at::Tensor y;                                                                       // [N, out]
  // fp32 on oneDNN; or frozen bf16 weights on fp32 activations (train.bf16), oneDNN's bf16 GEMM.
  const bool fp32_gemm = weight.scalar_type() == at::kFloat && onednn_sgemm();
  const bool bf16_gemm = weight.scalar_type() == at::kBFloat16 && !weight.requires_grad() && bf16_gemm_kernel();
  if (in_dtype == at::kFloat && (fp32_gemm || bf16_gemm)) {
    y = LinearFunction::apply(rows, weight, bias.defined() ? bias : at::empty({0}, weight.options()));
  } else {
    const auto dtype = weight.scalar_type();  // a bias kept in fp32 beside a bf16 weight follows it
    y = at::linear(rows.to(dtype), weight, bias.defined() ? bias.to(dtype) : bias).to(in_dtype);
  }
  if (delta_) delta_->add_to(y, rows);
  auto shape = x.sizes().vec();
  shape.back() = out_features;
  return y.view(shape);                                                               // [..., out]
}

void LinearImpl::pretty_print(std::ostream& stream) const {
  stream << "motif::Linear(in=" << in_features << ", out=" << out_features
         << ", bias=" << (bias.defined() ? "true" : "false") << (delta_ ? ", +delta" : "") << ")";
}

}  // namespace motif::model
