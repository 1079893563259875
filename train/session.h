// Everything a run needs, built from a TrainConfig: the model (loaded or randomly initialised),
// LoRA injected, the tokenizer and the batch builder. Shared by train, eval, score and rank.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "distributed/process_group.h"
#include "lora/adapter.h"
#include "model/llava.h"
#include "processor/tokenizer.h"
#include "train/batch.h"
#include "train/train_config.h"

namespace motif::train {

struct Session {
  TrainConfig config;
  model::LlavaConfig model_config;
  model::Llava model{nullptr};
  std::optional<lora::Adapter> adapter;
  std::shared_ptr<processor::Tokenizer> tokenizer;
  std::unique_ptr<BatchBuilder> builder;

  // (name, tensor) of everything that trains: adapter keys for LoRA, canonical names otherwise.
  std::vector<std::pair<std::string, at::Tensor>> trainable;

  // The data-parallel world a training session runs in (null: one process); the in-run
  // evaluation splits its batches over it.
  distributed::ProcessGroup* world = nullptr;
};

// Builds the model; with `adapter_dir` the adapter is loaded instead of freshly injected.
Session open_session(const TrainConfig& config, const std::string& adapter_dir = "");

// Marks what trains per config.trainable and the adapter; fills session.trainable.
void select_trainable(Session& session);

// For scoring only (motif eval/score/rank, bench score mode): eval mode, adapter dropout off, and
// the adapter merged into the base weights (W ← W + s·B·A: one GEMM per projection) when they are
// fp32 — merging into bf16 weights would round the adapter's small update away.
void prepare_for_scoring(Session& session);

}  // namespace motif::train

namespace motif::train {

// A finished (or checkpointed) run as a detector: its config, its final adapter (RUN/adapter, or
// RUN/best with best=true) and any fully trained base tensors (RUN/trainable.safetensors).
Session open_run(const std::string& run_dir, bool best = false);

}  // namespace motif::train
