// How commands that use a trained detector find it: a run folder (--run RUN [--best]) or a model
// plus a PEFT adapter (--model M --adapter A [--config C] [--tokenizer T]).
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "train/session.h"

namespace motif::cli {

struct DetectorOptions {
  std::string run, model, adapter, config, tokenizer = "checkpoints/llama-tokenizer/tokenizer.model";
  std::string system_prompt = "curious_user", question = "motif", dtype = "f32";
  std::string lora_dtype = "f32";  // bf16: the LoRA branch on the bf16 GEMM (train::score_with_bf16_lora)
  bool best = false;
  bool batch_invariant = false;  // products as fixed row tiles (kernels/batch_invariant.h)
};

std::shared_ptr<DetectorOptions> add_detector_options(CLI::App* cmd);
// Also sets the process's product mode from options.batch_invariant.
train::Session open_detector(const DetectorOptions& options);

// What answers files call the detector (model_vqa's "model_id"): the run folder's name (plus
// "/best"), else the adapter folder's, else the model's.
std::string detector_name(const DetectorOptions& options);

}  // namespace motif::cli
