// Row-major single-precision GEMM on raw pointers, straight into the fastest fp32 GEMM the process
// already has: oneDNN's dnnl_sgemm (LibTorch links libdnnl for its bf16/mkldnn ops; it JITs
// AVX-512 kernels) or else the BLAS's Fortran sgemm_ that ATen itself calls. Both found with
// dlsym, so no development package is needed.
//
// Why: this machine's environment pins OPENBLAS_CORETYPE=Haswell, so OpenBLAS (where at::mm
// goes) runs AVX2 kernels; oneDNN's fp32 GEMM measured 1.7-3x faster at MotIF's shapes
// (2048³ 376 vs 183 GFLOP/s on 2 threads; [990,635]·[635,64] 354 vs 117). And loops of many
// small products (the per-prompt attention blocks) pay less than through ATen's dispatch.
#pragma once

#include <cstdint>

namespace motif {

// c[m, n] = alpha · op(a)[m, k] · op(b)[k, n] + beta · c, every matrix row-major with the given row
// stride (elements); op(x) = xᵀ when trans_x (then x is stored [k, m] or [n, k]).
// oneDNN runs on the calling thread's OpenMP thread count (ATen's intra-op count), the BLAS on its own.
void gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
               int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc);

// The same with a and b in bf16 (raw bits) and c in fp32: oneDNN's dnnl_gemm_bf16bf16f32, which
// multiplies in bf16 and accumulates in fp32 (AVX-512 BF16 here: ~2x the fp32 GEMM). Only when
// onednn_bf16_gemm().
void bf16_gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const uint16_t* a,
                    int64_t lda, const uint16_t* b, int64_t ldb, float beta, float* c, int64_t ldc);
// dnnl_gemm_bf16bf16f32 is loaded and the bf16_gemm kernel is on.
bool onednn_bf16_gemm();

// Whether gemm_rows (and the fp32 products built on it) go to oneDNN: dnnl_sgemm is loaded and the
// onednn_gemm kernel is on (common/kernels.h).
bool onednn_sgemm();
// dnnl_sgemm is in the process at all.
bool onednn_sgemm_loaded();

}  // namespace motif
