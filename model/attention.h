// Which attention kernel each call takes (kernels/attention.h holds them and their reference):
// the fp32 kernels when the fused set has them (kernels/fused_or_reference.h), else eager
// attention as transformers 4.40 computes it. Queries carry the 1/sqrt(head_dim) factor.
#pragma once

#include <ATen/core/Tensor.h>

#include "kernels/attention.h"

namespace motif::model {

using kernels::eager_attention;

// Self-attention under a causal mask: q [B, H, T, d]; k, v [B, Hkv, T, d]; mask additive
// [1 or B, 1, T, T] hiding every key after its query (causal_mask with no prefix; key padding on
// top is fine) -> [B, T, H·d]. fp32 with the fused kernels: kernels::block_attention in `blocks` row blocks.
// Otherwise, or with blocks <= 1: eager_attention.
at::Tensor causal_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask,
                            int64_t blocks);
// Bidirectional attention without a mask (CLIP's tower): q [B, H, T, d]; k, v [B, Hkv, T, d] ->
// [B, T, H·d]. fp32 with the fused kernels: the causal kernel's autograd Function on raw GEMMs with
// one block and no mask; otherwise eager_attention.
at::Tensor full_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v);
// The row blocks worth it for T queries: T / 128, 1 to 8 (none below 256 positions).
int64_t causal_blocks(int64_t seq_len);

// q [G·K, H, T, d]; own_k, own_v [G·K, Hkv, S, d]; own_mask additive [G·K, 1, T, S];
// prefix_k, prefix_v [G, Hkv, P, d]; prefix_bias additive [G, 1, 1, P] or undefined (every prefix
// key visible) -> [G·K, T, H·d].
at::Tensor grouped_prefix_attention(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                    const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                    const at::Tensor& prefix_v, const at::Tensor& prefix_bias);

}  // namespace motif::model
