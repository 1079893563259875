// y = x·Wᵀ (+ b): ATen's linear (the reference) and the same products on kernels/fp32_gemm.h
// (oneDNN's sgemm, or its bf16 GEMM for frozen bf16 weights) as one autograd Function: backward
// dX = dY·W, dW = dYᵀ·X, db = Σ dY — the products autograd's linear backward computes.
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::kernels {

// x [N, in] fp32; weight [out, in] fp32, or bf16 and frozen (x and dY are then rounded to bf16
// for the products, fp32 results); bias [out] or undefined -> [N, out] fp32.
at::Tensor linear_on_gemm(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

// at::linear in the weight's dtype, returned in x's: x [N, in] -> [N, out].
at::Tensor linear_reference(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

}  // namespace motif::kernels
