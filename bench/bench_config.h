// `motif bench`'s settings: a run config (the model, precision, LoRA, optimizer and loss the
// timed steps use, as `motif train` reads it) plus the `bench:` mapping beside it in
// configs/bench/*.yaml — the synthetic prompts' fixed shape and the measurement's length.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "train/train_config.h"

namespace motif::bench {

struct BenchSettings {
  int64_t batch = 8;                 // plain mode: prompts per step, each with its own image
  int64_t groups = 1;                // group mode: images per step, `group` prompts each
  int64_t group = 11;                // prompts per image (1 positive + 10 negatives)
  int64_t prefix_tokens = 24;        // text tokens a group's prompts share (system, question start)
  int64_t continuation_tokens = 36;  // text tokens per prompt after the shared part
  int64_t steps = 10;                // measured steps
  int64_t warmup = 2;                // steps run before measuring
  double peak_seconds = 0.6;         // GEMM peak: timed window per matrix size (fp32 and bf16)
};

struct BenchConfig {
  train::TrainConfig run;
  BenchSettings bench;
};

// Reads `path`, applies overrides (train.bf16=true, bench.steps=3), validates both parts; errors
// name the file, line and key.
BenchConfig load_bench_config(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace motif::bench
