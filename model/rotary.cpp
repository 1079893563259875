#include "model/rotary.h"

#include <ATen/ATen.h>

#include "kernels/fused_or_reference.h"
#include "kernels/rope.h"

namespace motif::model {

std::pair<at::Tensor, at::Tensor> rope_cos_sin(const at::Tensor& position_ids, int64_t head_dim,
                                               double theta) {
  // Same op order as transformers 4.40 LlamaRotaryEmbedding, for identical float32 bits.
  const auto exponent = at::arange(0, head_dim, 2, at::kLong).to(at::kFloat) / static_cast<double>(head_dim);
  const auto inv_freq = 1.0 / at::pow(theta, exponent);                          // [d/2]
  const auto freqs = position_ids.to(at::kFloat).unsqueeze(-1) * inv_freq;       // [B, T, d/2]
  const auto emb = at::cat({freqs, freqs}, -1);                                  // [B, T, d]
  return {emb.cos(), emb.sin()};
}

at::Tensor rope_rows(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin, double scale) {
  const int64_t batch = x.size(0), seq_len = x.size(1);
  if (x.scalar_type() != at::kFloat || cos.scalar_type() != at::kFloat || x.size(3) % 2 != 0 || !fused(Kernel::rope)) {
    auto y = kernels::apply_rope(x.transpose(1, 2), cos, sin);
    if (scale != 1.0) y = y * scale;
    return y.transpose(1, 2);
  }
  const auto c = cos.expand({batch, seq_len, x.size(3)}).contiguous();
  const auto s = sin.expand({batch, seq_len, x.size(3)}).contiguous();
  return kernels::rope_rows_fused(x.contiguous(), c, s, scale);
}

}  // namespace motif::model
