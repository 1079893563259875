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

// Builds the model in the run's dtypes (use_run_dtypes); with `adapter_dir` the adapter is loaded
// instead of freshly injected.
Session open_session(const TrainConfig& config, const std::string& adapter_dir = "");

// The dtypes a run computes in, the same for training and for scoring its checkpoints (open_session
// applies them): the tensors config.trainable trains in full are fp32 masters (bf16 ones widened,
// exactly); under train.bf16 every other linear's weight is bf16 (oneDNN's bf16 GEMMs) and every
// other floating tensor fp32, so the activations stay fp32.
void use_run_dtypes(Session& session);

// Marks what trains per config.trainable and the adapter; fills session.trainable.
void select_trainable(Session& session);

// For long sessions (motif train, eval and serve, the bench): the decoder layers' frozen weights
// move from the checkpoint's mapping into the heap now, laid out as the shared-prefix pass
// multiplies by them (model::pack_two_part_weights, model::copy_mapped_weights_to_heap). The heap
// is on 2 MiB pages, the mapping on 4 KiB ones (docs/performance.md#huge-pages), every activation
// is allocated after the weights, and the resident set does not grow (the mapped pages are handed
// back). Ranks sharing a host (LOCAL_WORLD_SIZE > 1) keep the mapping: one page cache serves them
// all, where heap copies would hold the weights once per rank. Call after select_trainable (what
// trains stays as it is) and prepare_for_scoring (a merge replaces the weights), before the first forward.
// MOTIF_HEAP_WEIGHTS=0 leaves them as loaded, for comparisons (training's unfused products then
// read the mapping; scoring still packs q,k,v and gate,up at their first product). Returns what
// was done, for reports: "copied to the heap", or why they were left as loaded.
std::string frozen_weights_to_heap(Session& session);

// For scoring only (motif eval/score/rank, bench score mode): eval mode, adapter dropout off, and
// the adapter merged into the base weights (W ← W + s·B·A: one GEMM per projection) when they are
// fp32 — merging into bf16 weights would round the adapter's small update away.
void prepare_for_scoring(Session& session);

// For scoring only, opt in (`--lora-dtype bf16`), after prepare_for_scoring: the adapter's A and B
// rounded to bf16, so that the LoRA branch's products run on the bf16 GEMM like the frozen bf16
// weights' (lora::LoraDelta::round_factors_to_bf16). Scores move by bf16 rounding of the branch
// (docs/evaluation.md#bf16-lora-branch). ConfigError naming `where` unless the session has an
// unmerged adapter on bf16 frozen weights (fp32 weights carry the adapter merged, exactly).
void score_with_bf16_lora(Session& session, const std::string& where);

}  // namespace motif::train

namespace motif::train {

// A finished (or checkpointed) run as a detector: its config, its final adapter (RUN/adapter, or
// RUN/best with best=true) and any fully trained base tensors (RUN/trainable.safetensors).
Session open_run(const std::string& run_dir, bool best = false);

}  // namespace motif::train
