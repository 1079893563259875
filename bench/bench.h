// `motif bench`: times MotIF training or scoring steps on synthetic prompts of the shape a bench
// config (configs/bench/*.yaml) gives, and relates them to this machine's GEMM peak measured in
// the same run. Step phases are timed separately: data (building the inputs, or waiting for the
// shard reader with --shards), vision tower, LLM forward (projector, decoder, answer head),
// backward, optimizer (clipping + AdamW).
//
// Modes: plain (group 0): bench.batch prompts, one image each; group (group K > 0):
// bench.groups images with K prompts each, run as shared-prefix groups, or with share = false the
// very same prompts run as full sequences (each with its image) — the baseline for the sharing gain.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bench/bench_config.h"
#include "bench/step_flops.h"
#include "distributed/process_group.h"

namespace motif::bench {

struct BenchOptions {
  std::string mode = "train";  // train | score, or a comma list (train,score): the variants run
                               // in one process with their steps interleaved, and are compared
  int64_t group = -1;          // prompts per image; 0: plain batches; -1: bench.group
  bool share = true;           // group mode: share the image + prefix
  bool with_unshared = false;  // group mode: also run every mode without sharing (the baseline)
  int64_t steps = -1;          // -1: bench.steps
  std::string shards;          // optional: images from these shards through the prefetching reader;
                               // shards with this model's cached features (motif cache-features
                               // --config BENCH.yaml) feed those and the tower is skipped
  bool profile = false;        // also rank the measured steps' operators by self time
  bool with_reference_kernels = false;  // also run every variant on the plain ATen kernels
                                        // (kernels/fused_or_reference.h), interleaved: the fused kernels' gain
  std::vector<std::string> without_kernels;  // also run every variant with just this kernel on
                                             // its reference (kernels/fused_or_reference.h names), interleaved
  bool with_batch_invariant = false;  // also run every variant with batch-invariant products
                                      // (kernels/batch_invariant.h), interleaved: what the mode costs
  // Data-parallel (under motif launch): training steps average their gradients over the world
  // (train/data_parallel.h); samples/s and GFLOP/s are the world's, the peak rank 0's × world.
  distributed::ProcessGroup* world = nullptr;
  // The LoRA branch: "f32", "bf16", or both: every variant runs with each, steps interleaved.
  // Scoring's bf16 is train::score_with_bf16_lora (A, B rounded to bf16, the branch on the bf16
  // GEMM), training's is train.bf16_lora (fp32 masters, the products on the bf16 GEMM). Empty:
  // training as configured (train.bf16_lora), scoring f32.
  std::vector<std::string> lora_dtypes;
  bool bf16_deviation = true;  // with train.bf16: also one fp32 step on the same weights (at 7B an
                               // fp32 copy, 26 GiB, does not fit in 24 GB: --no-bf16-deviation)
};

struct PhaseSeconds {
  double data = 0, vision = 0, forward = 0, backward = 0, all_reduce = 0, optimizer = 0;
  double total() const { return data + vision + forward + backward + all_reduce + optimizer; }
};

// train.bf16 against fp32 on the same weights and inputs (one training step's forward/backward).
struct Bf16Deviation {
  double max_logit_diff = 0, max_abs_logit = 0;  // answer logits
  double max_prob_diff = 0;                      // softmax over the vocabulary
  double loss_diff = 0;
  double grad_relative_error = 0;                // ‖g_bf16 − g_fp32‖ / ‖g_fp32‖ over all trainable tensors
};

struct BenchResult {
  std::string mode, layout, precision;  // layout: plain | shared-prefix | unshared groups
  std::string kernels = "fused";         // KernelSet::label(): fused | reference | without NAME
  int threads = 1;       // OpenBLAS (and oneDNN) threads
  int aten_threads = 1;  // ATen's own ops (kernels/threads.h: configure_threads)
  double gemm_fp32_gflops = 0, gemm_bf16_gflops = 0;  // the peaks steps are held to (best engine)
  double gemm_fp32_blas_gflops = 0, gemm_fp32_onednn_gflops = 0;  // fp32 per engine (0: not loaded)
  double gemm_bf16_aten_gflops = 0, gemm_bf16_kernel_gflops = 0;   // bf16: at::mm; fp32 x bf16 weights
  bool native_bf16 = false;  // the bf16 weights' products on oneDNN's bf16 GEMM (else widened to fp32)
  double peak_between_steps = 0;  // the precision used, mean of the windows between measured rounds
  double peak_between_min = 0, peak_between_max = 0;
  int64_t steps = 0, prompts_per_step = 0, tokens_per_step = 0, images_per_step = 0;
  StepShape shape;
  StepFlops flops;       // per step
  PhaseSeconds seconds;  // per step (mean over measured steps)
  double samples_per_s = 0, tokens_per_s = 0, achieved_gflops = 0;
  double peak_fraction = 0;  // achieved / peak_between_steps
  int64_t peak_rss_mb = 0;
  int64_t huge_pages_mb = 0;  // anonymous memory on transparent huge pages after the steps
  std::string heap_pages;     // what the heap runs on (cli/huge_page_heap.h); empty: not said
  std::string frozen_weights; // train::frozen_weights_to_heap's account
  int world_size = 1;            // data-parallel ranks (1: one process)
  int64_t all_reduce_bytes = 0;  // fp32 gradient payload all-reduced per step
  // Data-parallel: one all-reduce of a large fp32 payload in the trainer's 25 MB buckets after the
  // steps, for the scaling model (docs/distributed.md): bytes, seconds.
  int64_t probe_bytes = 0;
  double probe_seconds = 0;
  bool cached_features = false;      // --shards carried this model's cached tower features
  std::optional<Bf16Deviation> bf16_deviation;  // with train.bf16
  std::string op_table;  // with BenchOptions.profile: top operators by self time (markdown)
  std::string gemm_table;  // with BenchOptions.profile: the raw GEMMs by shape (markdown)
};

// One result per variant, in the order of options.mode (each followed by its unshared baseline
// with with_unshared).
std::vector<BenchResult> run_bench(const BenchConfig& config, const BenchOptions& options);

// Readable report of one variant (tables).
std::string bench_report(const BenchResult& result);
// All variants, a ratio table when there are several, and the last line "samples_per_s: X" of
// the first variant.
std::string bench_report(const std::vector<BenchResult>& results);

}  // namespace motif::bench
