// Where the raw GEMMs' time goes. gemm_rows (oneDNN's or the BLAS's sgemm on raw pointers) is
// invisible to ATen's profiler, yet it runs most of a step's FLOPs: while recording, every call
// adds its time to the row of its shape, transposes, engine and thread count. Used by
// `motif bench --profile`; off (one relaxed atomic load per GEMM) otherwise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace motif {

struct GemmShapeTime {
  int64_t m = 0, n = 0, k = 0;  // [m, k]·[k, n]
  bool trans_a = false, trans_b = false;
  bool onednn = false;           // dnnl_sgemm, else the BLAS's sgemm_
  bool bf16 = false;             // dnnl_gemm_bf16bf16f32 (bf16 operands, fp32 result)
  int threads = 0;               // OpenMP threads (oneDNN) or OpenBLAS threads at the call
  int64_t calls = 0;
  double seconds = 0;
  double gflops() const { return seconds > 0 ? 2e-9 * m * n * k * calls / seconds : 0; }
};

namespace gemm_profile {

bool recording();
void start();  // records until stop(); rows accumulate over start/stop pairs until clear()
void stop();
void clear();
void record(const GemmShapeTime& call);  // adds one call (calls = 1) of `seconds`
// Every recorded shape, most time first.
std::vector<GemmShapeTime> shapes();
// Markdown table of the top `rows` shapes per step: calls, ms, GFLOP/s, share of all GEMM time.
std::string table(int64_t steps, int rows = 25);

}  // namespace gemm_profile
}  // namespace motif
