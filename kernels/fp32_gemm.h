// fp32 matrix products on tensors through gemm_rows (kernels/blas_gemm.h: oneDNN when loaded), so
// that the model's linears, LoRA and attention products — forward and backward — run on the
// faster GEMM. Without oneDNN (or with the onednn_gemm kernel off), and for other dtypes, they
// are at::mm / addmm.
//
// Operands: 2-D fp32 tensors with contiguous rows or columns (a transposed view enters as op = T,
// without a copy); anything else is copied first.
//
// b may be bf16 (frozen weights under train.bf16) while a is fp32: a is rounded to bf16 (round to
// nearest even, as .to(kBFloat16)) and the product of the two bf16 operands accumulates in fp32
// with an fp32 result (kernel bf16_gemm; else at::mm in bf16, cast back to fp32): on oneDNN's
// gemm_bf16bf16f32 where this CPU runs it (AVX-512), else both operands are widened to fp32 and
// multiplied on the fp32 GEMM — the same products (a product of two bf16 values is exact in
// fp32), at fp32's speed, with the weight still stored in bf16. a may be bf16 already (rounded
// once for several products); the result is fp32 all the same.
#pragma once

#include <ATen/core/Tensor.h>

namespace motif {

// alpha · a [m, k] · b [k, n] -> [m, n] (contiguous)
at::Tensor fp32_mm(const at::Tensor& a, const at::Tensor& b, float alpha = 1.0f);

// out [m, n] = alpha · a · b + beta · out (beta 0: out's old values are ignored, NaN included).
// out must have contiguous rows (any row stride: a block of a wider matrix is fine).
void fp32_mm_out(const at::Tensor& out, const at::Tensor& a, const at::Tensor& b, float alpha = 1.0f, float beta = 0.0f);

}  // namespace motif
