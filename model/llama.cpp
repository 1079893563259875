#include "model/llama.h"

#include <torch/torch.h>

#include <limits>

#include "common/error.h"
#include "model/gradient_checkpoint.h"
#include "model/rotary.h"

namespace motif::model {

LlamaAttentionImpl::LlamaAttentionImpl(const LlamaConfig& c, const at::TensorOptions& o)
    : n_heads(c.num_attention_heads), n_kv_heads(c.num_key_value_heads), head_dim(c.head_dim()) {
  q_proj = register_module("q_proj", Linear(c.hidden_size, n_heads * head_dim, false, o));
  k_proj = register_module("k_proj", Linear(c.hidden_size, n_kv_heads * head_dim, false, o));
  v_proj = register_module("v_proj", Linear(c.hidden_size, n_kv_heads * head_dim, false, o));
  o_proj = register_module("o_proj", Linear(n_heads * head_dim, c.hidden_size, false, o));
}

LayerKV LlamaAttentionImpl::keys_values(const at::Tensor& h, const at::Tensor& cos, const at::Tensor& sin) {
  const int64_t batch = h.size(0), seq_len = h.size(1);
  auto k = k_proj->forward(h).view({batch, seq_len, n_kv_heads, head_dim}).transpose(1, 2);
  auto v = v_proj->forward(h).view({batch, seq_len, n_kv_heads, head_dim}).transpose(1, 2);
  return {apply_rope(k, cos, sin), v};
}

at::Tensor LlamaAttentionImpl::forward(const at::Tensor& h, const at::Tensor& cos,
                                       const at::Tensor& sin, const at::Tensor& mask,
                                       const LayerKV* prefix, LayerKV* kv_out) {
  const int64_t batch = h.size(0), seq_len = h.size(1);
  // (B, T, H·d) -> (B, T, H, d) -> (B, H, T, d)
  auto q = q_proj->forward(h).view({batch, seq_len, n_heads, head_dim}).transpose(1, 2);
  auto k = k_proj->forward(h).view({batch, seq_len, n_kv_heads, head_dim}).transpose(1, 2);
  auto v = v_proj->forward(h).view({batch, seq_len, n_kv_heads, head_dim}).transpose(1, 2);
  q = apply_rope(q, cos, sin);
  k = apply_rope(k, cos, sin);
  if (kv_out != nullptr) *kv_out = {k, v};
  if (prefix != nullptr) {
    // Prefix [1 or B, Hkv, Tp, d] is shared by every row of the batch.
    k = at::cat({prefix->k.expand({batch, -1, -1, -1}), k}, 2);
    v = at::cat({prefix->v.expand({batch, -1, -1, -1}), v}, 2);
  }
  if (n_kv_heads != n_heads) {  // grouped-query attention: repeat each kv head
    const int64_t rep = n_heads / n_kv_heads;
    k = k.repeat_interleave(rep, 1);
    v = v.repeat_interleave(rep, 1);
  }
  // Eager attention: scores in the activation dtype, softmax in float32 (transformers 4.40).
  auto scores = at::matmul(q, k.transpose(2, 3)) / std::sqrt(static_cast<double>(head_dim));
  scores = scores + mask.to(scores.scalar_type());
  auto probs = at::softmax(scores, -1, at::kFloat).to(q.scalar_type());
  auto out = at::matmul(probs, v);                                   // (B, H, T, d)
  out = out.transpose(1, 2).reshape({batch, seq_len, n_heads * head_dim});
  return o_proj->forward(out);
}

LlamaMLPImpl::LlamaMLPImpl(const LlamaConfig& c, const at::TensorOptions& o) {
  gate_proj = register_module("gate_proj", Linear(c.hidden_size, c.intermediate_size, false, o));
  up_proj = register_module("up_proj", Linear(c.hidden_size, c.intermediate_size, false, o));
  down_proj = register_module("down_proj", Linear(c.intermediate_size, c.hidden_size, false, o));
}

at::Tensor LlamaMLPImpl::forward(const at::Tensor& h) {
  return down_proj->forward(at::silu(gate_proj->forward(h)) * up_proj->forward(h));
}

LlamaDecoderLayerImpl::LlamaDecoderLayerImpl(const LlamaConfig& c, const at::TensorOptions& o) {
  self_attn = register_module("self_attn", LlamaAttention(c, o));
  mlp = register_module("mlp", LlamaMLP(c, o));
  input_layernorm = register_module("input_layernorm", RMSNorm(c.hidden_size, c.rms_norm_eps, o));
  post_attention_layernorm =
      register_module("post_attention_layernorm", RMSNorm(c.hidden_size, c.rms_norm_eps, o));
}

at::Tensor LlamaDecoderLayerImpl::forward(const at::Tensor& x, const at::Tensor& cos,
                                          const at::Tensor& sin, const at::Tensor& mask,
                                          const LayerKV* prefix, LayerKV* kv_out) {
  auto h = x + self_attn->forward(input_layernorm->forward(x), cos, sin, mask, prefix, kv_out);
  return h + mlp->forward(post_attention_layernorm->forward(h));
}

LlamaModelImpl::LlamaModelImpl(const LlamaConfig& c, const at::TensorOptions& o) : config(c) {
  auto embed = register_module("embed_tokens", std::make_shared<torch::nn::Module>("Embedding"));
  embed_tokens_weight = make_param(*embed, "weight", {c.vocab_size, c.hidden_size}, o);
  layers = register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < c.num_hidden_layers; ++i) {
    layer_list.push_back(LlamaDecoderLayer(c, o));
    layers->push_back(layer_list.back());
  }
  norm = register_module("norm", RMSNorm(c.hidden_size, c.rms_norm_eps, o));
}

at::Tensor LlamaModelImpl::forward(const at::Tensor& inputs_embeds, const at::Tensor& position_ids,
                                   const at::Tensor& mask, const DecoderOptions& opts) {
  auto [cos, sin] = rope_cos_sin(position_ids, config.head_dim(), config.rope_theta);
  if (opts.kv_out != nullptr) opts.kv_out->assign(layer_list.size(), LayerKV{});
  auto h = inputs_embeds;
  for (size_t i = 0; i < layer_list.size(); ++i) {
    const LayerKV* prefix = opts.prefix != nullptr ? &(*opts.prefix)[i] : nullptr;
    LayerKV per_row;  // the prefix rows each batch row continues (gradients scatter back)
    if (prefix != nullptr && opts.prefix_rows.defined()) {
      per_row = {prefix->k.index_select(0, opts.prefix_rows), prefix->v.index_select(0, opts.prefix_rows)};
      prefix = &per_row;
    }
    LayerKV* kv_out = opts.kv_out != nullptr ? &(*opts.kv_out)[i] : nullptr;
    auto& layer = layer_list[i];
    if (opts.kv_only && i + 1 == layer_list.size()) {
      MOTIF_CHECK(kv_out != nullptr, "DecoderOptions.kv_only needs kv_out");
      *kv_out = layer->self_attn->keys_values(layer->input_layernorm->forward(h), cos, sin);
      return {};
    }
    // Checkpointing recomputes from x alone, so a prefix that needs gradients is never checkpointed.
    const bool prefix_needs_grad = prefix != nullptr && (prefix->k.requires_grad() || prefix->v.requires_grad());
    if (opts.checkpoint_layers && kv_out == nullptr && !prefix_needs_grad && at::GradMode::is_enabled()) {
      // The recomputation runs in backward, after this loop: keep the prefix by value.
      const bool has_prefix = prefix != nullptr;
      const LayerKV kv = has_prefix ? *prefix : LayerKV{};
      h = checkpointed(
          [layer, cos = cos, sin = sin, mask, has_prefix, kv](const at::Tensor& x) mutable {
            return layer->forward(x, cos, sin, mask, has_prefix ? &kv : nullptr, nullptr);
          },
          h);
    } else {
      h = layer->forward(h, cos, sin, mask, prefix, kv_out);
    }
    tap(opts.taps, "decoder_layer_" + std::to_string(i) + "_output", h);
  }
  h = norm->forward(h);
  tap(opts.taps, "final_norm_output", h);
  return h;
}

LlamaForCausalLMImpl::LlamaForCausalLMImpl(const LlamaConfig& c, const at::TensorOptions& o) {
  model = register_module("model", LlamaModel(c, o));
  lm_head = register_module("lm_head", Linear(c.hidden_size, c.vocab_size, false, o));
}

at::Tensor LlamaForCausalLMImpl::embed(const at::Tensor& ids) const {
  return at::embedding(model->embed_tokens_weight, ids);
}

at::Tensor causal_mask(const at::Tensor& attention_mask, int64_t prefix_len, c10::ScalarType dtype,
                       const at::Tensor& prefix_mask) {
  const int64_t batch = attention_mask.size(0), seq_len = attention_mask.size(1);
  const auto opts = at::TensorOptions().dtype(at::kBool);
  // allowed[b, i, j] for the segment: j <= i and key j is not padding.
  auto causal = at::ones({seq_len, seq_len}, opts).tril();                 // (T, T)
  auto keys = attention_mask.to(at::kBool).unsqueeze(1);                     // (B, 1, T)
  auto allowed = causal.unsqueeze(0) & keys;                                 // (B, T, T)
  if (prefix_len > 0) {
    auto prefix_keys = prefix_mask.defined()
                           ? prefix_mask.to(at::kBool).unsqueeze(1).expand({batch, seq_len, prefix_len})
                           : at::ones({batch, seq_len, prefix_len}, opts);
    allowed = at::cat({prefix_keys, allowed}, 2);
  }
  const double lowest = dtype == at::kBFloat16 ? -3.3895313892515355e38
                                               : static_cast<double>(std::numeric_limits<float>::lowest());
  auto mask = at::zeros(allowed.sizes(), at::TensorOptions().dtype(dtype));
  mask.masked_fill_(allowed.logical_not(), lowest);
  return mask.unsqueeze(1);                                                  // (B, 1, T, Tp + T)
}

}  // namespace motif::model
