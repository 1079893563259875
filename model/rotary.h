// Rotary position embedding, HF rotate_half convention (spec §3.3): dimension pairs (j, j+d/2),
// inv_freq[i] = 1 / theta^(2i/d) in float32, emb = cat(freqs, freqs), q' = q·cos + rotate_half(q)·sin.
// HF checkpoints already carry the permuted q/k rows this convention needs.
#pragma once

#include <ATen/core/Tensor.h>

#include <utility>

#include "kernels/rope.h"

namespace motif::model {

using kernels::apply_rope;

// position_ids [B, T] (int64) -> (cos, sin), each [B, T, head_dim] float32.
std::pair<at::Tensor, at::Tensor> rope_cos_sin(const at::Tensor& position_ids, int64_t head_dim,
                                               double theta);

// The rotation times `scale` (the attention's 1/sqrt(d) for queries, 1 for keys) on the projection's
// own layout: x [B, T, H, head_dim] -> [B, T, H, head_dim]. fp32 takes kernels::rope_rows_fused
// (bit-identical to apply_rope(...) * scale); other dtypes and the reference kernels the formula.
at::Tensor rope_rows(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin, double scale);

}  // namespace motif::model
