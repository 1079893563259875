// Data-parallel training over a distributed::ProcessGroup, as PyTorch DDP does it for the
// trainable parameters: every rank starts from the same state (checked, not assumed), reads its
// own share of the stream, and steps on the gradients averaged over the ranks.
//
//   rank r: forward/backward on its batch → GradientAverager::average (fp32 all-reduce in
//           buckets of ≤ bucket_bytes, ÷ world) → clip + NaN check + AdamW on the same numbers
//
// With equal per-rank batches the mean of the ranks' mean losses is the mean over the global
// batch, so 2 ranks × batch b step as 1 rank × batch 2b over the same items, to float summation
// order (tests/distributed/data_parallel_test.cpp states the tolerance). Exceptions: LoRA dropout
// draws its masks from each rank's own generator, and train.positive_weight ≠ 1 weights each
// rank's mean by its own positives.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "distributed/process_group.h"

namespace motif::train {

// What must agree across ranks before the first step, each as text or a hash.
struct StartFingerprint {
  std::string config;     // hash of the effective config (output folder and threads excluded)
  std::string data;       // the stream's shard fingerprint and per-rank length
  std::string trainable;  // hash of every trainable tensor's bytes, in order
  std::string resumed;    // the step resumed from ("" for a fresh run)
};

// A word-wise 64-bit hash of the tensors' bytes (names and shapes included), hex.
std::string tensors_hash(const std::vector<std::pair<std::string, at::Tensor>>& named);

// Compares every rank's fingerprint with rank 0's; a difference is a DistributedError on every
// rank naming the first rank and field that differ.
void verify_same_start(distributed::ProcessGroup& group, const StartFingerprint& mine);

// Gradients travel in fp32 buckets of at most this many bytes (DDP's default bucket size).
inline constexpr int64_t kGradientBucketBytes = int64_t{25} << 20;

class GradientAverager {
 public:
  // `trainable`: (name, parameter) as Session::trainable. The buckets are allocated once, here.
  GradientAverager(distributed::ProcessGroup& group,
                   const std::vector<std::pair<std::string, at::Tensor>>& trainable,
                   int64_t bucket_bytes = kGradientBucketBytes);
  // Every parameter's gradient becomes its mean over the ranks (an absent gradient counts as
  // zeros); returns the ranks' mean of `loss`.
  double average(double loss);
  int64_t bytes_per_step() const { return bytes_; }   // fp32 payload of one average()
  double last_seconds() const { return seconds_; }    // wall time of the last average()
  size_t buckets() const { return buckets_.size(); }

 private:
  distributed::ProcessGroup& group_;
  std::vector<at::Tensor> parameters_;
  struct Bucket {
    size_t first = 0, last = 0;  // [first, last) parameter indices
    at::Tensor flat;             // fp32: their gradients in order (+ the loss in the last bucket)
  };
  std::vector<Bucket> buckets_;
  int64_t bytes_ = 0;
  double seconds_ = 0.0;
};

}  // namespace motif::train
