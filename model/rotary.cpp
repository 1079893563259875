#include "model/rotary.h"

#include <torch/torch.h>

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

static at::Tensor rotate_half(const at::Tensor& x) {
  const int64_t half = x.size(-1) / 2;
  return at::cat({-x.slice(-1, half), x.slice(-1, 0, half)}, -1);
}

at::Tensor apply_rope(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin) {
  const auto c = cos.to(x.scalar_type()).unsqueeze(1);  // [B, 1, T, d]
  const auto s = sin.to(x.scalar_type()).unsqueeze(1);
  return x * c + rotate_half(x) * s;
}

}  // namespace motif::model
