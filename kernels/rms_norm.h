// RMSNorm as transformers' LlamaRMSNorm (v4.40) computes it, and the fused fp32 kernel that must
// equal it: forward a pass for the mean square and one for the output, backward one pass per row,
// instead of ATen's five ops and their backward. Every float operation after the mean square is the
// reference's; the mean square itself is summed in a different order (eight partial sums), so the
// results differ from the reference by float rounding only.
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::kernels {

// The reference in ATen ops: y = weight · (x32 · rsqrt(mean(x32²) + eps)).to(x.dtype).
at::Tensor rms_norm_reference(const at::Tensor& x, const at::Tensor& weight, double eps);

// The fused kernel: x [N, d] contiguous fp32, weight [d] fp32 -> [N, d].
at::Tensor rms_norm_rows(const at::Tensor& x, const at::Tensor& weight, double eps);

}  // namespace motif::kernels
