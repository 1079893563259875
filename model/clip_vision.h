// CLIP vision tower as LLaVA uses it (transformers 4.40 modeling_clip.py, spec §1): patch conv
// (no bias) + class/position embeddings, pre_layrnorm, pre-LN encoder layers with quick_gelu.
// Only the layers up to the selected hidden state are built (layer -2 of 24 → 23 layers);
// post_layernorm is never applied to the sequence, so it is not built either.
// Names below `vision_tower.vision_model.`: embeddings.{class_embedding, patch_embedding.weight,
// position_embedding.weight}, pre_layrnorm.*, encoder.layers.{i}.{self_attn.{q,k,v,out}_proj,
// layer_norm1, mlp.fc1, mlp.fc2, layer_norm2}.*
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "model/config.h"
#include "model/linear.h"
#include "model/module_util.h"
#include "model/norms.h"

namespace motif::model {

class ClipEncoderLayerImpl : public torch::nn::Module {
 public:
  ClipEncoderLayerImpl(const ClipVisionConfig& config, const at::TensorOptions& options);
  at::Tensor forward(const at::Tensor& h);  // [B, 1+P, Dv] -> same
  Linear q_proj{nullptr}, k_proj{nullptr}, v_proj{nullptr}, out_proj{nullptr};
  Linear fc1{nullptr}, fc2{nullptr};
  LayerNorm layer_norm1{nullptr}, layer_norm2{nullptr};
  int64_t n_heads, head_dim;
  bool quick_gelu;
};
TORCH_MODULE(ClipEncoderLayer);

class ClipVisionTowerImpl : public torch::nn::Module {
 public:
  // n_layers: encoder layers to build (LlavaConfig::vision_layers_used()).
  ClipVisionTowerImpl(const ClipVisionConfig& config, int64_t n_layers, const at::TensorOptions& options);
  // pixel_values [B, 3, S, S] -> hidden state after the last built layer [B, 1+P, Dv].
  // Taps: vision_embeddings (after pre_layrnorm), vision_layer_{i}_output.
  at::Tensor forward(const at::Tensor& pixel_values, Taps* taps = nullptr);
  ClipVisionConfig config;
  at::Tensor class_embedding;     // [Dv]
  at::Tensor patch_weight;        // [Dv, 3, p, p]
  at::Tensor position_embedding;  // [1+P, Dv]
  LayerNorm pre_layrnorm{nullptr};
  std::vector<ClipEncoderLayer> layer_list;
};
TORCH_MODULE(ClipVisionTower);

}  // namespace motif::model
