#include "model/norms.h"

#include <torch/torch.h>

#include "kernels/fused_or_reference.h"
#include "kernels/rms_norm.h"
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
  if (x.scalar_type() != at::kFloat || weight.scalar_type() != at::kFloat || !fused(Kernel::rms_norm)) {
    return kernels::rms_norm_reference(x, weight, eps);
  }
  const int64_t d = weight.size(0);
  auto y = kernels::rms_norm_rows(x.reshape({-1, d}).contiguous(), weight, eps);
  return y.view(x.sizes());
}

}  // namespace motif::model
