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

// The transformers formula in ATen ops: y = weight · (x32 · rsqrt(mean(x32²) + eps)).to(x.dtype).
at::Tensor rms_norm_reference(const at::Tensor& x, const at::Tensor& weight, double eps);

class RMSNormImpl : public torch::nn::Module {
 public:
  RMSNormImpl(int64_t dim, double eps, const at::TensorOptions& options);
  // rms_norm_reference's result. fp32 x and weight take one fused kernel (forward: a pass for the
  // mean square and one for the output; backward: one per row), instead of ATen's five ops and
  // their backward; every float operation after the mean square is the reference's, the mean
  // square itself is summed in a different order (eight partial sums), so results differ from the
  // reference by float rounding only.
  at::Tensor forward(const at::Tensor& x);  // [..., dim]
  at::Tensor weight;
  double eps;
};
TORCH_MODULE(RMSNorm);

}  // namespace motif::model
