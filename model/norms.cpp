#include "model/norms.h"

#include <torch/torch.h>

#include "model/module_util.h"

namespace motif::model {

LayerNormImpl::LayerNormImpl(int64_t dim, double eps_, const at::TensorOptions& options) : eps(eps_) {
  weight = make_param(*this, "weight", {dim}, options);
  bias = make_param(*this, "bias", {dim}, options);
}

at::Tensor LayerNormImpl::forward(const at::Tensor& x) {
  return at::layer_norm(x.to(weight.scalar_type()), {weight.size(0)}, weight, bias, eps).to(x.scalar_type());
}

RMSNormImpl::RMSNormImpl(int64_t dim, double eps_, const at::TensorOptions& options) : eps(eps_) {
  weight = make_param(*this, "weight", {dim}, options);
}

at::Tensor RMSNormImpl::forward(const at::Tensor& x) {
  const auto x32 = x.to(at::kFloat);
  const auto variance = x32.pow(2).mean(-1, /*keepdim=*/true);
  const auto normed = (x32 * at::rsqrt(variance + eps)).to(x.scalar_type());
  return weight * normed.to(weight.scalar_type());
}

}  // namespace motif::model
