// Rotary position embedding's rotation (HF rotate_half convention, spec §3.3): the reference
// formula q' = q·cos + rotate_half(q)·sin, and the fp32 kernel on the projection's own layout that
// must equal it bit for bit (the same float operations in the same order, one pass each way
// instead of ATen's neg/cat/mul/mul/add and their backward).
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::kernels {

// x [B, H, T, head_dim]; cos/sin [B, T, head_dim] (cast to x's dtype). The reference formula.
at::Tensor apply_rope(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin);

// The rotation times `scale` on x [B, T, H, head_dim] contiguous fp32, with cos/sin [B, T,
// head_dim] contiguous fp32 -> [B, T, H, head_dim]; equals apply_rope(x.transpose(1, 2), cos,
// sin).transpose(1, 2) * scale bit for bit.
at::Tensor rope_rows_fused(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin, double scale);

}  // namespace motif::kernels
