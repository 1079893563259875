// LLaVA-1.5 = CLIP vision tower (frozen) + mlp2x_gelu projector + LLaMA decoder
// (transformers 4.40 LlavaForConditionalGeneration). Parameter names equal the llava-hf
// checkpoint names (see weight_names.h).
//
// Usage:
//   auto model = Llava(config, at::TensorOptions().dtype(at::kFloat));
//   load_weights(*model, *open_tensor_source("model.safetensors"), {});
//   auto out = model->forward({input_ids, attention_mask, labels, pixel_values}, {});
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "model/clip_vision.h"
#include "model/config.h"
#include "model/image_merge.h"
#include "model/llama.h"
#include "model/projector.h"

namespace motif::model {

struct LlavaInputs {
  at::Tensor input_ids;        // [B, L] int64, image placeholder(s) per image
  at::Tensor attention_mask;   // [B, L] (1 = token, 0 = right padding)
  at::Tensor labels;           // [B, L] optional; ignore_index where unsupervised
  at::Tensor pixel_values;     // [N, 3, S, S], or undefined when vision_features is given
  at::Tensor vision_features;  // [N, P, Dv] selected tower features (frozen-tower cache)
};

struct ForwardOptions {
  bool full_logits = true;      // logits [B, T, V] over the merged sequence
  at::Tensor logit_positions;   // [B, K] merged positions whose logits to return instead
  bool checkpoint_layers = false;
  Taps* taps = nullptr;         // vision_selected_hidden_state, decoder_layer_{i}_output, ...
};

// The decoder's image tokens and the tower features they came from.
struct ImageFeatures {
  at::Tensor vision;     // [N, P, Dv] selected tower features
  at::Tensor projected;  // [N, P, D] after the projector
};

struct LlavaOutput {
  at::Tensor logits;            // [B, T, V] (full) or [B, K, V] (positions) or undefined
  at::Tensor loss;              // [] when labels were given: HF's shifted mean CE
  at::Tensor vision_features;   // [N, P, Dv]
  at::Tensor image_features;    // [N, P, D]
  MergedInputs merged;
};

class LlavaImpl : public torch::nn::Module {
 public:
  LlavaImpl(const LlavaConfig& config, const at::TensorOptions& options);

  // pixel_values [N, 3, S, S] -> selected features [N, P, Dv] (CLS dropped for "default").
  at::Tensor vision_features(const at::Tensor& pixel_values, Taps* taps = nullptr);
  // The same without a graph while the tower is frozen (LLaVA/MotIF, spec §1.3).
  at::Tensor tower_features(const at::Tensor& pixel_values, Taps* taps = nullptr);
  // The image tokens every path takes (forward, shared-prefix groups, the training step):
  // tower features computed before (the feature cache; [N, P, Dv], cast to the tower's dtype) or
  // else tower_features(pixel_values), then the projector. Both undefined: an empty result.
  ImageFeatures image_features(const at::Tensor& pixel_values, const at::Tensor& vision_features,
                               Taps* taps = nullptr);
  LlavaOutput forward(const LlavaInputs& inputs, const ForwardOptions& options = {});
  // Hidden states [..., D] -> logits [..., V].
  at::Tensor lm_logits(const at::Tensor& hidden);
  MergeOptions merge_options() const;

  LlavaConfig config;
  ClipVisionTower vision_model{nullptr};  // registered as vision_tower.vision_model
  Projector multi_modal_projector{nullptr};
  LlamaForCausalLM language_model{nullptr};
};
TORCH_MODULE(Llava);

// HF causal-LM loss: logits[t] predicts labels[t+1]; positions whose shifted mask is 0 or whose
// label is ignore_index are dropped; mean CE (float32) over the rest.
at::Tensor shifted_lm_loss(const at::Tensor& logits, const at::Tensor& labels,
                           const at::Tensor& attention_mask, int64_t ignore_index);

// The (batch, position) pairs whose logits the loss needs: t with labels[t+1] supervised.
// Returns [M, 2] int64 and the targets [M].
std::pair<at::Tensor, at::Tensor> supervised_positions(const at::Tensor& labels,
                                                       const at::Tensor& attention_mask,
                                                       int64_t ignore_index);

}  // namespace motif::model
