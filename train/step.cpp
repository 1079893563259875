#include "train/step.h"

#include <torch/torch.h>

#include "common/error.h"
#include "model/shared_prefix.h"

namespace motif::train {

LossSettings loss_settings(const TrainConfig& config, const BatchBuilder& builder) {
  LossSettings s;
  s.mode = config.train.loss;
  s.positive_weight = config.train.positive_weight;
  s.zero_id = builder.digit_id(0);
  s.one_id = builder.digit_id(1);
  s.checkpoint_layers = config.train.gradient_checkpointing;
  return s;
}

at::Tensor answer_loss(const at::Tensor& logits, const at::Tensor& labels, const LossSettings& s) {
  auto targets = at::where(labels == 1, s.one_id, s.zero_id);
  auto per_sample = at::cross_entropy_loss(logits, targets, {}, at::Reduction::None);
  if (s.positive_weight == 1.0) return per_sample.mean();
  auto weights = at::where(labels == 1, s.positive_weight, 1.0).to(at::kFloat);
  return (per_sample * weights).sum() / weights.sum();
}

StepLoss forward_and_loss(model::LlavaImpl& model, const Batch& batch, const LossSettings& s,
                          const TowerDone& tower_done) {
  model::LlavaInputs in = batch.inputs;
  if (!in.vision_features.defined() && in.pixel_values.defined()) {
    in.vision_features = model.tower_features(in.pixel_values);  // [N, P, Dv]
    in.pixel_values = at::Tensor();
  }
  if (tower_done) tower_done();
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.checkpoint_layers = s.checkpoint_layers;
  if (s.mode == LossMode::kLlava) return {model.forward(in, opts).loss, {}};
  in.labels = at::Tensor();
  opts.logit_positions = batch.answer_positions.unsqueeze(1);                     // [B, 1]
  auto logits = model.forward(in, opts).logits.squeeze(1).to(at::kFloat);        // [B, V]
  return {answer_loss(logits, batch.answer_labels, s), logits};
}

StepLoss forward_and_loss(model::LlavaImpl& model, const GroupBatch& batch, const LossSettings& s,
                          const TowerDone& tower_done) {
  MOTIF_CHECK(s.mode == LossMode::kAnswer, "shared-prefix groups train the answer loss only");
  model::SharedPrefixInputs in = batch.inputs;
  if (!in.vision_features.defined() && in.pixel_values.defined()) {
    in.vision_features = model.tower_features(in.pixel_values);  // [G, P, Dv]
    in.pixel_values = at::Tensor();
  }
  if (tower_done) tower_done();
  model::SharedPrefixOptions opts;
  opts.checkpoint_layers = s.checkpoint_layers;
  auto logits = model::forward_shared_prefix(model, in, opts).logits.to(at::kFloat);  // [R, V]
  return {answer_loss(logits, batch.answer_labels, s), logits};
}

}  // namespace motif::train
