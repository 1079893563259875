#include "kernels/rms_norm.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <vector>


namespace motif::kernels {

at::Tensor rms_norm_reference(const at::Tensor& x, const at::Tensor& weight, double eps) {
  const auto x32 = x.to(at::kFloat);
  const auto variance = x32.pow(2).mean(-1, /*keepdim=*/true);
  const auto normed = (x32 * at::rsqrt(variance + eps)).to(x.scalar_type());
  return weight * normed.to(weight.scalar_type());
}

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Σ x[i]·y[i] over n floats in eight partial sums, combined in double.
double dot8(const float* x, const float* y, int64_t n) {
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t i = 0;
  for (; i + 8 <= n; i += 8) {
    for (int j = 0; j < 8; ++j) acc[j] += x[i + j] * y[i + j];
  }
  double total = 0.0;
  for (int j = 0; j < 8; ++j) total += acc[j];
  for (; i < n; ++i) total += static_cast<double>(x[i]) * y[i];
  return total;
}

// 1/sqrt(mean(x²) + eps) per row of x [rows, d], as the reference rounds it after the mean.
float inverse_rms(const float* x, int64_t d, float eps) {
  const float variance = static_cast<float>(dot8(x, x, d)) / static_cast<float>(d);
  return 1.0f / std::sqrt(variance + eps);
}

// Rows per parallel task (and per partial sum of dW).
constexpr int64_t kNormRowGrain = 128;

struct RmsNormFunction : public torch::autograd::Function<RmsNormFunction> {
  // x [rows, d] contiguous fp32, weight [d] fp32.
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& weight, double eps) {
    const int64_t rows = x.size(0), d = x.size(1);
    auto y = at::empty_like(x);
    auto inv = at::empty({rows}, x.options());
    const float *xp = x.data_ptr<float>(), *w = weight.data_ptr<float>();
    float *yp = y.data_ptr<float>(), *ip = inv.data_ptr<float>();
    at::parallel_for(0, rows, kNormRowGrain, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) {
        const float* xr = xp + r * d;
        float* yr = yp + r * d;
        const float k = inverse_rms(xr, d, static_cast<float>(eps));
        ip[r] = k;
        for (int64_t i = 0; i < d; ++i) yr[i] = w[i] * (xr[i] * k);
      }
    });
    ctx->save_for_backward({x, weight, inv});
    return y;
  }

  // normed = x·k, y = w·normed: dnormed = dy·w; dx = k·dnormed − x·k³·Σ(dnormed·x)/d; dw = Σ_rows dy·normed.
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x = saved[0], &weight = saved[1], &inv = saved[2];
    const auto dy = grads[0].contiguous();
    const int64_t rows = x.size(0), d = x.size(1);
    const float *xp = x.data_ptr<float>(), *w = weight.data_ptr<float>(), *ip = inv.data_ptr<float>();
    const float* gp = dy.data_ptr<float>();
    at::Tensor dx, dw;
    if (ctx->needs_input_grad(0)) {
      dx = at::empty_like(x);
      float* dp = dx.data_ptr<float>();
      at::parallel_for(0, rows, kNormRowGrain, [&](int64_t begin, int64_t end) {
        std::vector<float> dn(static_cast<size_t>(d));
        for (int64_t r = begin; r < end; ++r) {
          const float *xr = xp + r * d, *gr = gp + r * d;
          float* dr = dp + r * d;
          for (int64_t i = 0; i < d; ++i) dn[i] = gr[i] * w[i];
          const float k = ip[r];
          const float c = static_cast<float>(dot8(dn.data(), xr, d) * k * k * k / static_cast<double>(d));
          for (int64_t i = 0; i < d; ++i) dr[i] = k * dn[i] - xr[i] * c;
        }
      });
    }
    if (ctx->needs_input_grad(1)) {
      // Partial sums over fixed chunks of rows (in parallel), added in chunk order: the same bits
      // on any thread count.
      const int64_t chunks = (rows + kNormRowGrain - 1) / kNormRowGrain;
      std::vector<double> partial(static_cast<size_t>(chunks * d), 0.0);
      at::parallel_for(0, chunks, 1, [&](int64_t begin, int64_t end) {
        for (int64_t c = begin; c < end; ++c) {
          double* acc = partial.data() + c * d;
          for (int64_t r = c * kNormRowGrain; r < std::min(rows, (c + 1) * kNormRowGrain); ++r) {
            const float *xr = xp + r * d, *gr = gp + r * d;
            const float k = ip[r];
            for (int64_t i = 0; i < d; ++i) acc[i] += static_cast<double>(gr[i]) * (xr[i] * k);
          }
        }
      });
      dw = at::empty_like(weight);
      float* wp = dw.data_ptr<float>();
      for (int64_t i = 0; i < d; ++i) {
        double total = 0.0;
        for (int64_t c = 0; c < chunks; ++c) total += partial[c * d + i];
        wp[i] = static_cast<float>(total);
      }
    }
    return {dx, dw, at::Tensor()};
  }
};

}  // namespace

at::Tensor rms_norm_rows(const at::Tensor& x, const at::Tensor& weight, double eps) {
  return RmsNormFunction::apply(x, weight, eps);
}

}  // namespace motif::kernels
