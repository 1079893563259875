#include "train/gemm_peak.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>

#include "common/runtime.h"

namespace motif::train {

double measure_gemm_gflops(c10::ScalarType dtype, double seconds_per_size) {
  using Clock = std::chrono::steady_clock;
  at::NoGradGuard no_grad;
  // bf16 GEMMs run on oneDNN in ATen's pool: measure them with every thread, as a bf16 run has.
  const int aten = at::get_num_threads();
  if (dtype != at::kFloat) at::set_num_threads(configured_threads());
  double best = 0.0;
  for (const int64_t n : {1024, 2048}) {
    auto a = at::randn({n, n}).to(dtype), b = at::randn({n, n}).to(dtype);
    auto c = at::empty({n, n}, a.options());
    at::mm_out(c, a, b);  // warm-up (packing buffers, thread pool)
    const double flops = 2.0 * static_cast<double>(n) * static_cast<double>(n) * static_cast<double>(n);
    const auto end = Clock::now() + std::chrono::duration<double>(seconds_per_size);
    while (Clock::now() < end) {
      const auto t0 = Clock::now();
      at::mm_out(c, a, b);
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      best = std::max(best, flops / s / 1e9);
    }
  }
  if (at::get_num_threads() != aten) at::set_num_threads(aten);
  return best;
}

}  // namespace motif::train
