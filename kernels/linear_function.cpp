#include "kernels/linear_function.h"

#include <torch/torch.h>

#include "kernels/fp32_gemm.h"

namespace motif::kernels {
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

at::Tensor linear_on_gemm(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  return LinearFunction::apply(x, weight, bias.defined() ? bias : at::empty({0}, weight.options()));
}

at::Tensor linear_reference(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  const auto dtype = weight.scalar_type();  // a bias kept in fp32 beside a bf16 weight follows it
  return at::linear(x.to(dtype), weight, bias.defined() ? bias.to(dtype) : bias).to(x.scalar_type());
}

}  // namespace motif::kernels
