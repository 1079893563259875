// LayerNorm (CLIP: affine, eps 1e-5) and RMSNorm (LLaMA: computed in float32, cast back to the
// input dtype, then multiplied by the weight — transformers LlamaRMSNorm, v4.40).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

namespace motif::model {

class LayerNormImpl : public torch::nn::Module {
 public:
  LayerNormImpl(int64_t dim, double eps, const at::TensorOptions& options);
  at::Tensor forward(const at::Tensor& x);  // [..., dim]
  at::Tensor weight, bias;
  double eps;
};
TORCH_MODULE(LayerNorm);

class RMSNormImpl : public torch::nn::Module {
 public:
  RMSNormImpl(int64_t dim, double eps, const at::TensorOptions& options);
  // kernels::rms_norm_reference's result; fp32 x and weight take the fused kernel
  // (kernels/rms_norm.h) unless the reference kernels are chosen.
  at::Tensor forward(const at::Tensor& x);  // [..., dim]
  at::Tensor weight;
  double eps;
};
TORCH_MODULE(RMSNorm);

}  // namespace motif::model
