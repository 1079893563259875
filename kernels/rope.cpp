#include "kernels/rope.h"

#include <torch/torch.h>

#include "kernels/parallel_rows.h"

namespace motif::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Calls f(in_row, cos_row, sin_row, out_row) for every row r and head h of in/out [rows, heads, d];
// cos/sin are [rows, d], shared by a row's heads. Rows split over ATen's threads (each row's
// result is its own: the same bits on any thread count).
template <typename F>
void for_each_head_row(const float* in, const float* cos, const float* sin, int64_t rows, int64_t heads, int64_t d,
                       float* out, F&& f) {
  parallel_rows(rows, 64, [&](int64_t r) {
    for (int64_t h = 0; h < heads; ++h) {
      const int64_t at = (r * heads + h) * d;
      f(in + at, cos + r * d, sin + r * d, out + at);
    }
  });
}

// y = (x·cos + rotate_half(x)·sin)·scale; rotate_half(x) = (-x[half:], x[:half]). Each product and
// sum rounds as in the ATen graph.
void rope_forward(const float* x, const float* cos, const float* sin, float scale, int64_t rows, int64_t heads,
                  int64_t d, float* y) {
  const int64_t half = d / 2;
  for_each_head_row(x, cos, sin, rows, heads, d, y, [&](const float* xr, const float* c, const float* s, float* yr) {
    for (int64_t i = 0; i < half; ++i) {
      const float a = xr[i] * c[i], b = (-xr[i + half]) * s[i];
      yr[i] = (a + b) * scale;
    }
    for (int64_t i = half; i < d; ++i) {
      const float a = xr[i] * c[i], b = xr[i - half] * s[i];
      yr[i] = (a + b) * scale;
    }
  });
}

// dx = g·cos + rotate_halfᵀ(g·sin), g = dy·scale; rotate_halfᵀ(u) = (u[half:], -u[:half]).
void rope_backward(const float* dy, const float* cos, const float* sin, float scale, int64_t rows, int64_t heads,
                   int64_t d, float* dx) {
  const int64_t half = d / 2;
  for_each_head_row(dy, cos, sin, rows, heads, d, dx, [&](const float* gr, const float* c, const float* s, float* dr) {
    for (int64_t i = 0; i < half; ++i) {
      const float g = gr[i] * scale, g2 = gr[i + half] * scale;
      dr[i] = g * c[i] + g2 * s[i + half];
    }
    for (int64_t i = half; i < d; ++i) {
      const float g = gr[i] * scale, g1 = gr[i - half] * scale;
      dr[i] = g * c[i] + (-(g1 * s[i - half]));
    }
  });
}

struct RopeFunction : public torch::autograd::Function<RopeFunction> {
  // x [B, T, H, d] contiguous fp32; cos/sin [B, T, d] contiguous fp32.
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin,
                            double scale) {
    auto y = at::empty_like(x);
    rope_forward(x.data_ptr<float>(), cos.data_ptr<float>(), sin.data_ptr<float>(), static_cast<float>(scale),
                 x.size(0) * x.size(1), x.size(2), x.size(3), y.data_ptr<float>());
    ctx->save_for_backward({cos, sin});
    ctx->saved_data["scale"] = scale;
    return y;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto dy = grads[0].contiguous();
    auto dx = at::empty_like(dy);
    rope_backward(dy.data_ptr<float>(), saved[0].data_ptr<float>(), saved[1].data_ptr<float>(),
                  static_cast<float>(ctx->saved_data["scale"].toDouble()), dy.size(0) * dy.size(1), dy.size(2),
                  dy.size(3), dx.data_ptr<float>());
    return {dx, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

at::Tensor rotate_half(const at::Tensor& x) {
  const int64_t half = x.size(-1) / 2;
  return at::cat({-x.slice(-1, half), x.slice(-1, 0, half)}, -1);
}

}  // namespace

at::Tensor apply_rope(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin) {
  const auto c = cos.to(x.scalar_type()).unsqueeze(1);  // [B, 1, T, d]
  const auto s = sin.to(x.scalar_type()).unsqueeze(1);
  return x * c + rotate_half(x) * s;
}


at::Tensor rope_rows_fused(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin, double scale) {
  return RopeFunction::apply(x, cos, sin, scale);
}

}  // namespace motif::kernels
