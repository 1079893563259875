#include "model/module_util.h"

#include <torch/torch.h>

#include "common/error.h"

namespace motif::model {

at::Tensor make_param(torch::nn::Module& m, const std::string& name, at::IntArrayRef shape,
                      const at::TensorOptions& options) {
  return m.register_parameter(name, at::empty(shape, options.requires_grad(false)),
                              /*requires_grad=*/false);
}

}  // namespace motif::model
