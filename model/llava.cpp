#include "model/llava.h"

#include <torch/torch.h>

#include <optional>

#include "common/error.h"

namespace motif::model {

LlavaImpl::LlavaImpl(const LlavaConfig& c, const at::TensorOptions& o) : config(c) {
  c.validate();
  auto tower = register_module("vision_tower", std::make_shared<torch::nn::Module>("ClipVisionModel"));
  vision_model = tower->register_module("vision_model",
                                        ClipVisionTower(c.vision, c.vision_layers_used(), o));
  multi_modal_projector =
      register_module("multi_modal_projector", Projector(c.vision.hidden_size, c.text.hidden_size, o));
  language_model = register_module("language_model", LlamaForCausalLM(c.text, o));
}

MergeOptions LlavaImpl::merge_options() const {
  MergeOptions m;
  m.image_token_index = config.image_token_index;
  m.pad_token_id = config.pad_token_id;
  m.ignore_index = config.ignore_index;
  return m;
}

at::Tensor LlavaImpl::vision_features(const at::Tensor& pixel_values, Taps* taps) {
  auto hidden = vision_model->forward(pixel_values, taps);  // hidden_states[feature_layer]
  tap(taps, "vision_selected_hidden_state", hidden);
  if (config.vision_feature_select_strategy == "full") return hidden;
  return hidden.slice(1, 1);  // drop CLS → (N, P, Dv)
}

at::Tensor LlavaImpl::tower_features(const at::Tensor& pixel_values, Taps* taps) {
  std::optional<at::NoGradGuard> no_grad;
  if (!vision_model->class_embedding.requires_grad()) no_grad.emplace();
  return vision_features(pixel_values, taps);
}

ImageFeatures LlavaImpl::image_features(const at::Tensor& pixel_values, const at::Tensor& cached, Taps* taps) {
  ImageFeatures out;
  if (cached.defined()) {
    check_shape(cached, {-1, config.image_tokens(), config.vision.hidden_size}, "vision_features");
    // Cached features (motif cache-features) enter in the dtype the tower computes in, so the
    // rest of the forward sees what vision_features() would have returned.
    out.vision = cached.to(vision_model->class_embedding.scalar_type());
  } else if (pixel_values.defined()) {
    out.vision = tower_features(pixel_values, taps);
  }
  if (out.vision.defined()) out.projected = multi_modal_projector->forward(out.vision);
  return out;
}

at::Tensor LlavaImpl::lm_logits(const at::Tensor& hidden) {
  return language_model->lm_head->forward(hidden);
}

std::pair<at::Tensor, at::Tensor> supervised_positions(const at::Tensor& labels,
                                                       const at::Tensor& attention_mask,
                                                       int64_t ignore_index) {
  auto next_labels = labels.slice(1, 1);                                   // (B, T-1)
  auto keep = (next_labels != ignore_index) & (attention_mask.slice(1, 1) != 0);
  auto where = keep.nonzero();                                             // (M, 2): b, t
  auto targets = next_labels.index({where.select(1, 0), where.select(1, 1)});
  return {where, targets};
}

at::Tensor shifted_lm_loss(const at::Tensor& logits, const at::Tensor& labels,
                           const at::Tensor& attention_mask, int64_t ignore_index) {
  auto [where, targets] = supervised_positions(labels, attention_mask, ignore_index);
  auto picked = logits.index({where.select(1, 0), where.select(1, 1)});    // (M, V)
  return at::cross_entropy_loss(picked.to(at::kFloat), targets);
}

LlavaOutput LlavaImpl::forward(const LlavaInputs& in, const ForwardOptions& opts) {
  LlavaOutput out;
  const auto image = image_features(in.pixel_values, in.vision_features, opts.taps);
  out.vision_features = image.vision;
  out.image_features = image.projected;
  if (out.image_features.defined()) tap(opts.taps, "image_features", out.image_features);
  auto lm = language_model;
  out.merged = merge_image_features(
      in.input_ids, in.attention_mask, in.labels, out.image_features,
      [lm](const at::Tensor& ids) { return lm->embed(ids); }, merge_options());
  tap(opts.taps, "merged_inputs_embeds", out.merged.inputs_embeds);
  const auto& m = out.merged;
  auto mask = causal_mask(m.attention_mask, 0, m.inputs_embeds.scalar_type());
  DecoderOptions dec;
  dec.checkpoint_layers = opts.checkpoint_layers;
  dec.taps = opts.taps;
  dec.causal = true;  // the mask above
  // Answer-only last layer when just one position per row is asked for and there is no loss.
  const bool one_position = !opts.full_logits && !m.labels.defined() && opts.logit_positions.defined() &&
                            opts.logit_positions.dim() == 2 && opts.logit_positions.size(1) == 1;
  if (one_position) dec.last_layer_query = opts.logit_positions.select(1, 0).to(at::kLong);
  auto hidden = language_model->model->forward(m.inputs_embeds, m.position_ids, mask, dec);
  if (one_position) {
    out.logits = lm_logits(hidden);                                         // (B, 1, V)
  } else if (opts.full_logits) {
    out.logits = lm_logits(hidden);
  } else if (opts.logit_positions.defined()) {
    auto idx = opts.logit_positions.to(at::kLong);                         // (B, K)
    auto rows = at::arange(idx.size(0), at::kLong).unsqueeze(1).expand_as(idx);
    out.logits = lm_logits(hidden.index({rows, idx}));                     // (B, K, V)
  }
  if (m.labels.defined()) {
    if (out.logits.defined() && opts.full_logits) {
      out.loss = shifted_lm_loss(out.logits, m.labels, m.attention_mask, config.ignore_index);
    } else {
      // Answer-only head: lm_head just at the supervised positions.
      auto [where, targets] = supervised_positions(m.labels, m.attention_mask, config.ignore_index);
      auto picked = lm_logits(hidden.index({where.select(1, 0), where.select(1, 1)}));
      out.loss = at::cross_entropy_loss(picked.to(at::kFloat), targets);
    }
  }
  return out;
}

}  // namespace motif::model
