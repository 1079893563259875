#include "model/clip_vision.h"

#include <torch/torch.h>

#include "model/attention.h"

namespace motif::model {

ClipEncoderLayerImpl::ClipEncoderLayerImpl(const ClipVisionConfig& c, const at::TensorOptions& o)
    : n_heads(c.num_attention_heads), head_dim(c.head_dim()), quick_gelu(c.hidden_act == "quick_gelu") {
  auto attn = register_module("self_attn", std::make_shared<torch::nn::Module>("ClipAttention"));
  q_proj = attn->register_module("q_proj", Linear(c.hidden_size, c.hidden_size, true, o));
  k_proj = attn->register_module("k_proj", Linear(c.hidden_size, c.hidden_size, true, o));
  v_proj = attn->register_module("v_proj", Linear(c.hidden_size, c.hidden_size, true, o));
  out_proj = attn->register_module("out_proj", Linear(c.hidden_size, c.hidden_size, true, o));
  layer_norm1 = register_module("layer_norm1", LayerNorm(c.hidden_size, c.layer_norm_eps, o));
  auto mlp = register_module("mlp", std::make_shared<torch::nn::Module>("ClipMLP"));
  fc1 = mlp->register_module("fc1", Linear(c.hidden_size, c.intermediate_size, true, o));
  fc2 = mlp->register_module("fc2", Linear(c.intermediate_size, c.hidden_size, true, o));
  layer_norm2 = register_module("layer_norm2", LayerNorm(c.hidden_size, c.layer_norm_eps, o));
}

at::Tensor ClipEncoderLayerImpl::forward(const at::Tensor& x) {
  const int64_t batch = x.size(0), seq_len = x.size(1);
  // Bidirectional attention, no mask; q scaled before the product (CLIPAttention).
  auto h = layer_norm1->forward(x);
  const double scale = 1.0 / std::sqrt(static_cast<double>(head_dim));
  auto heads = [&](const at::Tensor& t) {  // (B, T, Dv) -> (B, H, T, d)
    return t.view({batch, seq_len, n_heads, head_dim}).transpose(1, 2);
  };
  auto q = heads(q_proj->forward(h) * scale);
  auto k = heads(k_proj->forward(h));
  auto v = heads(v_proj->forward(h));
  auto attn = full_attention(q, k, v);  // (B, T, H·d): softmax(q·kᵀ)·v, no mask
  auto y = x + out_proj->forward(attn);
  auto m = fc1->forward(layer_norm2->forward(y));
  m = quick_gelu ? m * at::sigmoid(1.702 * m) : at::gelu(m);
  return y + fc2->forward(m);
}

ClipVisionTowerImpl::ClipVisionTowerImpl(const ClipVisionConfig& c, int64_t n_layers,
                                         const at::TensorOptions& o)
    : config(c) {
  auto emb = register_module("embeddings", std::make_shared<torch::nn::Module>("ClipEmbeddings"));
  class_embedding = make_param(*emb, "class_embedding", {c.hidden_size}, o);
  auto patch = emb->register_module("patch_embedding", std::make_shared<torch::nn::Module>("Conv2d"));
  patch_weight = make_param(*patch, "weight", {c.hidden_size, c.num_channels, c.patch_size, c.patch_size}, o);
  auto pos = emb->register_module("position_embedding", std::make_shared<torch::nn::Module>("Embedding"));
  position_embedding = make_param(*pos, "weight", {c.num_patches() + 1, c.hidden_size}, o);
  pre_layrnorm = register_module("pre_layrnorm", LayerNorm(c.hidden_size, c.layer_norm_eps, o));
  auto encoder = register_module("encoder", std::make_shared<torch::nn::Module>("ClipEncoder"));
  auto layers = encoder->register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < n_layers; ++i) {
    layer_list.push_back(ClipEncoderLayer(c, o));
    layers->push_back(layer_list.back());
  }
}

at::Tensor ClipVisionTowerImpl::forward(const at::Tensor& pixel_values, Taps* taps) {
  check_shape(pixel_values, {-1, config.num_channels, config.image_size, config.image_size},
              "vision tower pixel_values");
  const int64_t batch = pixel_values.size(0);
  auto patches = at::conv2d(pixel_values.to(patch_weight.scalar_type()), patch_weight, {},
                            /*stride=*/config.patch_size);             // (B, Dv, g, g)
  patches = patches.flatten(2).transpose(1, 2);                         // (B, P, Dv), raster order
  auto cls = class_embedding.view({1, 1, -1}).expand({batch, 1, -1});   // (B, 1, Dv)
  auto h = at::cat({cls, patches}, 1) + position_embedding.unsqueeze(0);
  h = pre_layrnorm->forward(h);
  tap(taps, "vision_embeddings", h);
  for (size_t i = 0; i < layer_list.size(); ++i) {
    h = layer_list[i]->forward(h);
    tap(taps, "vision_layer_" + std::to_string(i) + "_output", h);
  }
  return h;
}

}  // namespace motif::model
