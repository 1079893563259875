// The MotIF training step's forward and loss, defined once: `motif train` (pairs and groups) and
// `motif bench` both call forward_and_loss, so the bench times exactly what trains.
//
//   image tokens (the tower on the pixels, or cached tower features) -> decoder -> loss
//
// answer loss (MotIF): cross-entropy over the vocabulary at the position predicting the answer
// digit, positives weighted by train.positive_weight; llava loss: LLaVA's shifted mean over "▁",
// the digit and "</s>" (pairs only).
#pragma once

#include <functional>

#include "model/llava.h"
#include "train/batch.h"
#include "train/group_batch.h"
#include "train/train_config.h"

namespace motif::train {

struct LossSettings {
  LossMode mode = LossMode::kAnswer;
  double positive_weight = 1.0;
  int64_t zero_id = 0, one_id = 0;  // the answer digits' token ids
  bool checkpoint_layers = false;   // train.gradient_checkpointing
};
LossSettings loss_settings(const TrainConfig& config, const BatchBuilder& builder);

struct StepLoss {
  at::Tensor loss;           // [] fp32
  at::Tensor answer_logits;  // [R, V] fp32 at the answer positions (undefined for the llava loss)
};

// Called once the vision tower has run (or was skipped), before the decoder.
using TowerDone = std::function<void()>;

StepLoss forward_and_loss(model::LlavaImpl& model, const Batch& batch, const LossSettings& settings,
                          const TowerDone& tower_done = {});
StepLoss forward_and_loss(model::LlavaImpl& model, const GroupBatch& batch, const LossSettings& settings,
                          const TowerDone& tower_done = {});

// The answer loss of logits [R, V] (fp32) at the answer positions for labels [R] (0/1).
at::Tensor answer_loss(const at::Tensor& logits, const at::Tensor& labels, const LossSettings& settings);

}  // namespace motif::train
