#include "bench/gemm_peak.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>
#include <vector>

#include "kernels/blas_gemm.h"
#include "kernels/blas_threads.h"
#include "kernels/fp32_gemm.h"
#include "kernels/threads.h"

namespace motif::bench {
namespace {

// Best GFLOP/s of product(c, a, b) on n x n matrices over a window per size.
// a is in a_dtype, b in b_dtype, c in a_dtype.
double best_rate(c10::ScalarType a_dtype, c10::ScalarType b_dtype, double seconds_per_size,
                 const std::function<void(at::Tensor&, const at::Tensor&, const at::Tensor&)>& product,
                 const std::vector<int64_t>& sizes = {1024, 2048}) {
  double best = 0.0;
  for (const int64_t n : sizes) {
    auto a = at::randn({n, n}).to(a_dtype), b = at::randn({n, n}).to(b_dtype);
    auto c = at::empty({n, n}, a.options());
    product(c, a, b);  // warm-up (packing buffers, thread pool, JIT)
    const double flops = 2.0 * static_cast<double>(n) * static_cast<double>(n) * static_cast<double>(n);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds_per_size);
    while (std::chrono::steady_clock::now() < end) {
      const auto t0 = std::chrono::steady_clock::now();
      product(c, a, b);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      best = std::max(best, flops / s / 1e9);
    }
  }
  return best;
}

}  // namespace

GemmPeak measure_gemm_peak(c10::ScalarType dtype, double seconds_per_size) {
  at::NoGradGuard no_grad;
  GemmPeak peak;
  {
    // bf16 GEMMs run on oneDNN in ATen's pool: measure them with every thread, as a bf16 run has.
    std::optional<OpenMpThreads> all;
    if (dtype != at::kFloat) all.emplace(configured_threads());
    const bool fallback = dtype != at::kFloat && !native_bf16_gemm();
    peak.blas_gflops = best_rate(
        dtype, dtype, seconds_per_size, [](at::Tensor& c, const at::Tensor& a, const at::Tensor& b) { at::mm_out(c, a, b); },
        fallback ? std::vector<int64_t>{1024} : std::vector<int64_t>{1024, 2048});
  }
  if (dtype == at::kFloat && onednn_sgemm()) {
    OpenMpThreads all(configured_threads());  // as fp32 runs on oneDNN have it (kernels/threads.h)
    peak.onednn_gflops = best_rate(dtype, dtype, seconds_per_size,
                                   [](at::Tensor& c, const at::Tensor& a, const at::Tensor& b) { fp32_mm_out(c, a, b); });
  }
  if (dtype == at::kBFloat16 && bf16_gemm_kernel()) {
    // What train.bf16's linears run: fp32 activations times a bf16 weight (fp32 result).
    OpenMpThreads all(configured_threads());
    peak.onednn_gflops = best_rate(at::kFloat, dtype, seconds_per_size,
                                   [](at::Tensor& c, const at::Tensor& a, const at::Tensor& b) { fp32_mm_out(c, a, b); });
  }
  peak.gflops = std::max(peak.blas_gflops, peak.onednn_gflops);
  return peak;
}

}  // namespace motif::bench
