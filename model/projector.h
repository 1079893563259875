// LLaVA-1.5 `mlp2x_gelu` projector: Linear(Dv→D) → exact-erf GELU → Linear(D→D) (spec §2).
// Names: multi_modal_projector.linear_{1,2}.{weight,bias} (original LLaVA: mm_projector.{0,2}).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "model/linear.h"

namespace motif::model {

class ProjectorImpl : public torch::nn::Module {
 public:
  ProjectorImpl(int64_t vision_hidden, int64_t text_hidden, const at::TensorOptions& options);
  at::Tensor forward(const at::Tensor& features);  // [N, P, Dv] -> [N, P, D]
  Linear linear_1{nullptr}, linear_2{nullptr};
};
TORCH_MODULE(Projector);

}  // namespace motif::model
