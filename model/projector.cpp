#include "model/projector.h"

#include <torch/torch.h>

namespace motif::model {

ProjectorImpl::ProjectorImpl(int64_t vision_hidden, int64_t text_hidden, const at::TensorOptions& o) {
  linear_1 = register_module("linear_1", Linear(vision_hidden, text_hidden, true, o));
  linear_2 = register_module("linear_2", Linear(text_hidden, text_hidden, true, o));
}

at::Tensor ProjectorImpl::forward(const at::Tensor& features) {
  return linear_2->forward(at::gelu(linear_1->forward(features)));  // gelu: approximate="none"
}

}  // namespace motif::model
