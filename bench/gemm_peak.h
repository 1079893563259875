// This machine's matrix-multiply rate, measured in-process (so a benchmark compares its step
// against the peak of the same run, threads and load): the best of several timed windows of
// square products into a preallocated output, on every GEMM engine the step may use.
#pragma once

#include <c10/core/ScalarType.h>

namespace motif::bench {

struct GemmPeak {
  double gflops = 0;          // the best engine: what a step at this precision is held to
  double blas_gflops = 0;     // at::mm (the system BLAS for fp32, oneDNN for bf16)
  double onednn_gflops = 0;   // kernels/fp32_gemm.h's own path (0 when not taken): fp32 on oneDNN;
                              // bf16: fp32 activations x bf16 weights (natively, or widened)
};

// fp32 or bf16 GEMM, the best over sizes 1024 and 2048. at::mm in bf16 where oneDNN has no bf16
// GEMM (no AVX-512) runs at a few GFLOP/s — a fallback rate, not a peak: timed at 1024 only (a
// 2048³ product would take ~5 s).
GemmPeak measure_gemm_peak(c10::ScalarType dtype, double seconds_per_size = 0.6);

}  // namespace motif::bench
