// This machine's matrix-multiply rate, measured in-process (so a benchmark compares its step
// against the peak of the same run, threads and load): the best of several timed windows of
// square at::mm into a preallocated output.
#pragma once

#include <c10/core/ScalarType.h>

namespace motif::train {

// GFLOP/s of fp32 or bf16 GEMM, the best over sizes 1024 and 2048.
double measure_gemm_gflops(c10::ScalarType dtype, double seconds_per_size = 0.6);

}  // namespace motif::train
