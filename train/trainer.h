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

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "data/pair_stream.h"
#include "train/session.h"
#include "train/train_config.h"

namespace motif::train {

struct TrainResult {
  int64_t steps = 0;
  double final_loss = 0.0;
  std::string run_dir;
};

// What one in-run evaluation found: the value of eval.metric the best adapter is chosen by (none
// when undefined, e.g. no predicted positives) and the fields of its metrics.jsonl line (the loop
// adds "step").
struct EvalOutcome {
  std::optional<double> metric;
  nlohmann::json record;
};

// The loop's periodic evaluation (every eval.every_steps, at epoch ends and at the last step),
// called with the model in eval mode and the adapter's dropout off; nullopt when there was nothing
// to evaluate. eval/in_run_evaluator.h gives the one on the run's own shards.
using InRunEvaluator =
    std::function<std::optional<EvalOutcome>(Session& session, const data::FeatureCachePolicy& features, int64_t step)>;

// Starts a fresh run in config.output_dir (which must not hold a run), or continues the run in
// `resume_dir` from its newest checkpoint. Without an evaluator nothing is evaluated in the run
// and no best/ adapter is kept.
TrainResult run_training(const TrainConfig& config, const InRunEvaluator& evaluate = {});
TrainResult resume_training(const std::string& resume_dir, const InRunEvaluator& evaluate = {});

}  // namespace motif::train
