// `motif train`: the loop. LoRA (+ projector) fine-tuning with AdamW param groups, cosine warmup
// schedule, gradient accumulation and clipping, periodic eval and checkpoints, exact resume.
//
// Run folder layout:
//   RUN/config.yaml                 resolved config
//   RUN/metrics.jsonl               one JSON object per logged step / eval
//   RUN/checkpoints/step-NNNNNNN/   trainable.safetensors, optimizer.pt, state.json (+ adapter/)
//   RUN/adapter/                    final PEFT adapter (adapter_config.json, adapter_model.safetensors,
//                                   non_lora_trainables.safetensors)
//   RUN/best/                       adapter with the best eval metric (+ trainable.safetensors when
//                                   base tensors train in full)
#pragma once

#include <string>

#include "train/train_config.h"

namespace motif::train {

struct TrainResult {
  int64_t steps = 0;
  double final_loss = 0.0;
  std::string run_dir;
};

// Starts a fresh run in config.output_dir (which must not hold a run), or continues the run in
// `resume_dir` from its newest checkpoint.
TrainResult run_training(const TrainConfig& config);
TrainResult resume_training(const std::string& resume_dir);

}  // namespace motif::train
