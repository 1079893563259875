// Linears that read the same input — q, k, v; gate, up — as one product over all their output
// columns, y = x·[W_1; …; W_n]ᵀ, with their LoRA branches from one x·[A_1; …; A_n]ᵀ product, each
// s_i·(x·A_iᵀ)·B_iᵀ accumulated into its own columns. One autograd Function: backward accumulates
// dX = Σ dY_i·W_i + dT·[A] in the GEMMs (beta 1) instead of one dX per linear plus their sums.
// The reference is each linear on its own (model/shared_input_linears.h decides which runs);
// results agree to float rounding (tests/kernels/fused_ops_test.cpp).
#pragma once

#include <ATen/core/Tensor.h>

#include <vector>

namespace motif::kernels {

// x [N, in] fp32; all_weights [Σ out_i, in], the frozen weights W_i [out_i, in] packed as
// consecutive row blocks of one buffer (fp32, or bf16 on oneDNN's bf16 GEMM); lora_a A_i [r_i, in],
// lora_b B_i [out_i, r_i] and scalings s_i for every linear or for none -> Y_i [N, out_i], column
// views of one [N, Σ out_i] buffer.
std::vector<at::Tensor> shared_input_product(const at::Tensor& x, const at::Tensor& all_weights,
                                             const std::vector<at::Tensor>& weights,
                                             const std::vector<at::Tensor>& lora_a,
                                             const std::vector<at::Tensor>& lora_b,
                                             const std::vector<double>& scalings);

}  // namespace motif::kernels
