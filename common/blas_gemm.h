// Row-major single-precision GEMM straight into the process's BLAS: the Fortran sgemm_ that
// ATen itself calls for fp32 products (found with dlsym, so no BLAS development package is needed).
//
// For loops of many small products, where ATen's dispatch and per-block view bookkeeping cost more
// than the arithmetic: the shared-prefix groups' per-prompt attention blocks (90x64x90 at MotIF's
// shapes, 88 blocks per layer and pass) took ~20k select/as_strided/narrow calls per training step
// through at::mm_out.
#pragma once

#include <cstdint>

namespace motif {

// c[m, n] = alpha · op(a)[m, k] · op(b)[k, n] + beta · c, every matrix row-major with the given row
// stride (elements); op(x) = xᵀ when trans_x (then x is stored [k, m] or [n, k]).
void gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
               int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc);

}  // namespace motif
