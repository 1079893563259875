#include "model/linear.h"

#include <torch/torch.h>

#include "model/module_util.h"

namespace motif::model {

LinearImpl::LinearImpl(int64_t in, int64_t out, bool has_bias, const at::TensorOptions& options)
    : in_features(in), out_features(out) {
  weight = make_param(*this, "weight", {out, in}, options);
  if (has_bias) bias = make_param(*this, "bias", {out}, options);
}

at::Tensor LinearImpl::forward(const at::Tensor& x) {
  // Frozen weights may be stored in bf16 while activations are fp32 (or the reverse under
  // autocast): compute in the weight's dtype, return in the input's.
  const auto in_dtype = x.scalar_type();
  auto y = at::linear(x.to(weight.scalar_type()), weight, bias).to(in_dtype);
  if (delta_) y = y + delta_->forward(x);
  return y;
}

void LinearImpl::pretty_print(std::ostream& stream) const {
  stream << "motif::Linear(in=" << in_features << ", out=" << out_features
         << ", bias=" << (bias.defined() ? "true" : "false") << (delta_ ? ", +delta" : "") << ")";
}

}  // namespace motif::model
