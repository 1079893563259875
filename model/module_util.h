// Small helpers shared by the model modules: parameter creation with explicit TensorOptions (so a
// model can be built on the meta device to count parameters without allocating), shape checks,
// and the optional debug-tap map that exposes intermediates by the golden fixtures' names.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include <map>
#include <string>
#include <vector>

#include "kernels/tensor_checks.h"

namespace motif::model {

using Taps = std::map<std::string, at::Tensor>;

inline void tap(Taps* taps, const std::string& name, const at::Tensor& t) {
  if (taps != nullptr) (*taps)[name] = t.detach();
}

// Registers an uninitialised parameter (weights are loaded or initialised afterwards).
at::Tensor make_param(torch::nn::Module& m, const std::string& name, at::IntArrayRef shape,
                      const at::TensorOptions& options);

}  // namespace motif::model
