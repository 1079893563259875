// Strict weight loading: every parameter filled exactly once, every checkpoint tensor used or
// knowingly skipped (weight_names.h is_known_unused; CLIP layers past the selected one). All
// problems — missing, unexpected, wrong shape — are collected and reported in one WeightError
// naming the file of each tensor.
#pragma once

#include <torch/nn/module.h>

#include <string>
#include <vector>

#include "model/config.h"
#include "weights/tensor_source.h"
#include "weights/weight_names.h"

namespace motif::weights {

struct LoadOptions {
  // Parameters take this dtype; tensors already in it are used zero-copy (mmap'd safetensors).
  c10::ScalarType dtype = at::kFloat;
  // Each parameter keeps its checkpoint tensor's dtype instead (zero-copy for every mapped tensor,
  // a mixed-dtype file stays mixed): for commands that stream the weights through once (convert,
  // merge) and cast each tensor as they write it, never for running the model.
  bool keep_stored_dtype = false;
  // Names (canonical) allowed to be absent, e.g. when a separate CLIP checkpoint is expected.
  std::vector<std::string> optional_prefixes;
};

struct LoadReport {
  Layout layout = Layout::kUnknown;
  size_t loaded = 0;
  std::vector<std::string> skipped;  // checkpoint names knowingly unused
};

LoadReport load_weights(torch::nn::Module& model, const model::LlavaConfig& config,
                        const TensorSource& source, const LoadOptions& options = {});

}  // namespace motif::weights
