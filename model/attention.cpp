#include "model/attention.h"

#include <torch/torch.h>

#include "common/error.h"
#include "common/blas_threads.h"

namespace motif::model {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// bmm for many small matrices (a group's per-prompt blocks, 90x64x90 at MotIF's shapes), forward
// and backward on one BLAS thread. Backward is autograd's bmm backward.
struct SmallBmmFunction : public torch::autograd::Function<SmallBmmFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& a, const at::Tensor& b) {
    SmallGemmScope small;
    ctx->save_for_backward({a, b});
    return at::bmm(a, b);  // (N, M, K)·(N, K, L) -> (N, M, L)
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& g = grads[0];
    SmallGemmScope small;
    at::Tensor da, db;
    if (ctx->needs_input_grad(0)) da = g.bmm(saved[1].transpose(1, 2));
    if (ctx->needs_input_grad(1)) db = saved[0].transpose(1, 2).bmm(g);
    return {da, db};
  }
};

// (..., M, K)·(..., K, L) over the leading dims, through SmallBmmFunction.
at::Tensor small_matmul(const at::Tensor& a, const at::Tensor& b) {
  const int64_t m = a.size(-2), k = a.size(-1), l = b.size(-1);
  auto shape = a.sizes().vec();
  shape.back() = l;
  return SmallBmmFunction::apply(a.reshape({-1, m, k}), b.reshape({-1, k, l})).view(shape);
}

// [B, Hkv, S, d] -> [B, H, S, d], each kv head repeated H/Hkv times in place (repeat_kv).
at::Tensor repeat_kv(const at::Tensor& x, int64_t heads) {
  const int64_t kv_heads = x.size(1);
  return kv_heads == heads ? x : x.repeat_interleave(heads / kv_heads, 1);
}

}  // namespace

at::Tensor eager_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask) {
  const int64_t heads = q.size(1);
  MOTIF_CHECK(heads % k.size(1) == 0, "attention: {} query heads are not a multiple of {} kv heads", heads, k.size(1));
  auto scores = at::matmul(q, repeat_kv(k, heads).transpose(2, 3));          // (B, H, T, S)
  if (mask.defined()) scores.add_(mask.to(scores.scalar_type()));
  auto probs = at::softmax(scores, -1, at::kFloat).to(q.scalar_type());
  auto out = at::matmul(probs, repeat_kv(v, heads));                          // (B, H, T, d)
  return out.transpose(1, 2).reshape({q.size(0), q.size(2), heads * q.size(3)});
}

at::Tensor grouped_prefix_attention(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                    const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                    const at::Tensor& prefix_v, const at::Tensor& prefix_bias) {
  const int64_t rows = q.size(0), heads = q.size(1), t = q.size(2), d = q.size(3);
  const int64_t groups = prefix_k.size(0), kv_heads = prefix_k.size(1), p = prefix_k.size(2);
  const int64_t s = own_k.size(2);
  MOTIF_CHECK(groups > 0 && rows % groups == 0, "grouped attention: {} rows do not split into {} groups", rows, groups);
  MOTIF_CHECK(heads % kv_heads == 0, "attention: {} query heads are not a multiple of {} kv heads", heads, kv_heads);
  const int64_t per_group = rows / groups, rep = heads / kv_heads;
  // Queries by group and head: (G·K, H, T, d) -> (G, H, K, T, d); one copy, as matmul would make.
  auto qg = q.view({groups, per_group, heads, t, d}).permute({0, 2, 1, 3, 4}).contiguous();
  // Prefix part: per group and kv head one GEMM over all rep·K·T query rows.
  auto scores_prefix = at::matmul(qg.view({groups, kv_heads, rep * per_group * t, d}),
                                  prefix_k.transpose(2, 3))                   // (G, Hkv, rep·K·T, P)
                           .view({groups, heads, per_group, t, p});
  if (prefix_bias.defined()) {
    scores_prefix.add_(prefix_bias.to(scores_prefix.scalar_type()).view({groups, 1, 1, 1, p}));
  }
  // Own part: per row and head, (T, d) x (d, S).
  auto by_group = [&](const at::Tensor& x) {  // (G·K, Hkv, S, d) -> (G, H, K, S, d)
    auto g = x.view({groups, per_group, kv_heads, s, d}).permute({0, 2, 1, 3, 4});
    if (rep == 1) return g;
    return g.unsqueeze(2).expand({groups, kv_heads, rep, per_group, s, d}).reshape({groups, heads, per_group, s, d});
  };
  auto scores_own = small_matmul(qg, by_group(own_k).transpose(3, 4));        // (G, H, K, T, S)
  scores_own.add_(own_mask.to(scores_own.scalar_type()).view({groups, per_group, 1, t, s}).transpose(1, 2));
  auto scores = at::cat({scores_prefix, scores_own}, -1);                     // (G, H, K, T, P+S)
  auto probs = at::softmax(scores, -1, at::kFloat).to(q.scalar_type());
  // split (not two narrows): its backward concatenates the two gradients instead of zero-filling
  // a full-size gradient per part and adding them.
  const auto parts = at::split_with_sizes(probs, {p, s}, -1);
  auto out = at::matmul(parts[0].view({groups, kv_heads, rep * per_group * t, p}), prefix_v)
                 .view({groups, heads, per_group, t, d});
  out = out + small_matmul(parts[1], by_group(own_v));                        // (G, H, K, T, d)
  return out.permute({0, 2, 3, 1, 4}).reshape({rows, t, heads * d});          // (G, K, T, H, d): rows in order
}

}  // namespace motif::model
