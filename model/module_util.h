// Small helpers shared by the model modules: parameter creation with explicit TensorOptions (so a
// model can be built on the meta device to count parameters without allocating), shape checks,
// and the optional debug-tap map that exposes intermediates by the golden fixtures' names.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include <map>
#include <string>
#include <vector>

namespace motif::model {

using Taps = std::map<std::string, at::Tensor>;

inline void tap(Taps* taps, const std::string& name, const at::Tensor& t) {
  if (taps != nullptr) (*taps)[name] = t.detach();
}

// Registers an uninitialised parameter (weights are loaded or initialised afterwards).
at::Tensor make_param(torch::nn::Module& m, const std::string& name, at::IntArrayRef shape,
                      const at::TensorOptions& options);

// "expected [*, 577, 1024], got [2, 50, 1024]" (-1 = any) as a motif::Error naming `what`.
void check_shape(const at::Tensor& t, const std::vector<int64_t>& expected, const std::string& what);

std::string shape_str(at::IntArrayRef shape);

}  // namespace motif::model
