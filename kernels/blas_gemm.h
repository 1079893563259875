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
// multiplies in bf16 and accumulates in fp32 (~2x the fp32 GEMM with AVX-512 BF16). Only when
// native_bf16_gemm().
void bf16_gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const uint16_t* a,
                    int64_t lda, const uint16_t* b, int64_t ldb, float beta, float* c, int64_t ldc);
// The bf16_gemm kernel is on: fp32 activations times frozen bf16 weights take fp32_mm's own bf16
// path (kernels/fp32_gemm.h) — natively when native_bf16_gemm(), else widened to fp32.
bool bf16_gemm_kernel();
// dnnl_gemm_bf16bf16f32 is loaded and runs on this CPU: checked once with a 1x1 product, since
// oneDNN only implements it with AVX-512 (elsewhere it returns "unimplemented"), and not forced
// off by ScopedWidenedBf16Gemm.
bool native_bf16_gemm();
// While alive, native_bf16_gemm() is false: the widened path runs on any CPU (tests, bench A/B).
class ScopedWidenedBf16Gemm {
 public:
  ScopedWidenedBf16Gemm();
  ~ScopedWidenedBf16Gemm();
  ScopedWidenedBf16Gemm(const ScopedWidenedBf16Gemm&) = delete;
  ScopedWidenedBf16Gemm& operator=(const ScopedWidenedBf16Gemm&) = delete;

 private:
  bool previous_;
};

// Whether gemm_rows (and the fp32 products built on it) go to oneDNN: dnnl_sgemm is loaded and the
// onednn_gemm kernel is on (kernels/fused_or_reference.h).
bool onednn_sgemm();
// dnnl_sgemm is in the process at all.
bool onednn_sgemm_loaded();

}  // namespace motif
