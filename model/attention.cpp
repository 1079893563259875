#include "model/attention.h"

#include <ATen/ATen.h>

#include <algorithm>

#include "common/error.h"
#include "kernels/fused_or_reference.h"
#include "kernels/tensor_checks.h"

namespace motif::model {

int64_t causal_blocks(int64_t seq_len) { return std::clamp<int64_t>(seq_len / 128, 1, 8); }

at::Tensor causal_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask,
                            int64_t blocks) {
  const int64_t heads = q.size(1), t = q.size(2);
  MOTIF_CHECK(heads % k.size(1) == 0, "attention: {} query heads are not a multiple of {} kv heads", heads, k.size(1));
  MOTIF_CHECK(k.size(2) == t && mask.defined() && mask.dim() == 4 && mask.size(2) == t && mask.size(3) == t &&
                  (mask.size(0) == 1 || mask.size(0) == q.size(0)),
              "causal attention: mask {} does not cover {} queries x {} keys", shape_str(mask.sizes()), t, k.size(2));
  if (!kernels::all_float({q, k, v}) || !fused(Kernel::causal_blocks) || blocks <= 1 || t < blocks) {
    return eager_attention(q, k, v, mask);
  }
  return kernels::block_attention(q, k, v, mask, blocks);
}

at::Tensor full_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v) {
  MOTIF_CHECK(q.size(1) % k.size(1) == 0, "attention: {} query heads are not a multiple of {} kv heads", q.size(1),
              k.size(1));
  if (!kernels::all_float({q, k, v}) || !fused(Kernel::vision_attention) || k.size(2) != q.size(2)) {
    return eager_attention(q, k, v, {});
  }
  return kernels::block_attention(q, k, v, {}, 1);
}

at::Tensor grouped_prefix_attention(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                    const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                    const at::Tensor& prefix_v, const at::Tensor& prefix_bias) {
  const int64_t rows = q.size(0), heads = q.size(1);
  const int64_t groups = prefix_k.size(0), kv_heads = prefix_k.size(1);
  MOTIF_CHECK(groups > 0 && rows % groups == 0, "grouped attention: {} rows do not split into {} groups", rows, groups);
  MOTIF_CHECK(heads % kv_heads == 0, "attention: {} query heads are not a multiple of {} kv heads", heads, kv_heads);
  if (kernels::all_float({q, own_k, prefix_k}) && fused(Kernel::grouped_attention)) {
    return kernels::grouped_prefix_attention_fused(q, own_k, own_v, own_mask, prefix_k, prefix_v, prefix_bias);
  }
  return kernels::grouped_prefix_attention_reference(q, own_k, own_v, own_mask, prefix_k, prefix_v, prefix_bias);
}

}  // namespace motif::model
