// LLaMA's MLP activation, silu(gate)·up, as one autograd Function for fp32 (kernel silu_mul):
// forward reads gate and up once and writes the product (ATen's silu and mul write and re-read
// silu(gate) in between); backward computes both gradients in one pass from the saved gate and up
// (autograd's graph saves silu(gate) as well and runs silu_backward and two muls). The exp is
// kernels/vector_math's, so results equal at::silu(gate) * up to float rounding.
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::kernels {

// gate, up [N, F] (rows contiguous, any row stride: column blocks of one product are fine) -> [N, F]
at::Tensor silu_mul(const at::Tensor& gate, const at::Tensor& up);

}  // namespace motif::kernels
