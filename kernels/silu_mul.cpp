#include "kernels/silu_mul.h"

#include <torch/torch.h>

#include "common/error.h"
#include "kernels/fused_or_reference.h"
#include "kernels/parallel_rows.h"
#include "kernels/tensor_checks.h"
#include "kernels/vector_math.h"

namespace motif::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Rows per parallel task ([N, 1376] at the bench's shapes: 8 rows ≈ 11k elements).
constexpr int64_t kSiluRowGrain = 8;

struct SiluMulFunction : public torch::autograd::Function<SiluMulFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& gate, const at::Tensor& up) {
    const int64_t rows = gate.size(0), width = gate.size(1);
    auto h = at::empty({rows, width}, gate.options());
    const float *g = gate.data_ptr<float>(), *u = up.data_ptr<float>();
    float* out = h.data_ptr<float>();
    const int64_t gs = gate.stride(0), us = up.stride(0);
    parallel_rows(rows, kSiluRowGrain, [&](int64_t r) { vec::silu_mul(g + r * gs, u + r * us, out + r * width, width); });
    ctx->save_for_backward({gate, up});
    return h;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &gate = saved[0], &up = saved[1];
    const auto dh = grads[0].contiguous();
    const int64_t rows = gate.size(0), width = gate.size(1);
    auto dgate = at::empty({rows, width}, gate.options()), dup = at::empty({rows, width}, up.options());
    const float *g = gate.data_ptr<float>(), *u = up.data_ptr<float>(), *d = dh.data_ptr<float>();
    float *dg = dgate.data_ptr<float>(), *du = dup.data_ptr<float>();
    const int64_t gs = gate.stride(0), us = up.stride(0);
    parallel_rows(rows, kSiluRowGrain, [&](int64_t r) {
      vec::silu_mul_backward(d + r * width, g + r * gs, u + r * us, dg + r * width, du + r * width, width);
    });
    return {dgate, dup};
  }
};

bool is_row_major_matrix(const at::Tensor& x) { return x.dim() == 2 && x.stride(1) == 1; }

}  // namespace

at::Tensor silu_mul(const at::Tensor& gate, const at::Tensor& up) {
  MOTIF_CHECK(gate.sizes() == up.sizes(), "MLP: gate {} and up {} differ in shape", shape_str(gate.sizes()),
              shape_str(up.sizes()));
  if (!fused(Kernel::silu_mul) || gate.scalar_type() != at::kFloat || up.scalar_type() != at::kFloat) {
    return at::silu(gate) * up;
  }
  const auto width = gate.size(-1);
  auto g = gate.reshape({-1, width}), u = up.reshape({-1, width});
  if (!is_row_major_matrix(g)) g = g.contiguous();
  if (!is_row_major_matrix(u)) u = u.contiguous();
  auto h = SiluMulFunction::apply(g, u);  // [N, F]
  return gate.dim() == 2 ? h : h.view(gate.sizes());
}

}  // namespace motif::kernels
