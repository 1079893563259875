#include "lora/lora_linear.h"

#include <cmath>

#include <torch/torch.h>

#include "common/error.h"

namespace motif::lora {

LoraWeightImpl::LoraWeightImpl(int64_t rows, int64_t cols) {
  weight =
      register_parameter("weight", at::zeros({rows, cols}, at::TensorOptions().dtype(at::kFloat)));
}

LoraDelta::LoraDelta(
    model::LinearImpl& base, int64_t r, double scaling, double dropout, uint64_t seed)
    : scaling_(scaling), dropout_(dropout) {
  MOTIF_CHECK(base.named_children().find("lora_A") == nullptr, "this Linear already has LoRA");
  a_ = base.register_module("lora_A", std::make_shared<LoraWeightImpl>(r, base.in_features));
  b_ = base.register_module("lora_B", std::make_shared<LoraWeightImpl>(base.out_features, r));
  // kaiming_uniform_(a=√5) on [r, in]: gain √(2/(1+5)), bound = gain·√(3/in) = 1/√in.
  const double bound = 1.0 / std::sqrt(static_cast<double>(base.in_features));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  at::NoGradGuard no_grad;
  a_->weight.uniform_(-bound, bound, gen);
  set_training(base.is_training());
}

void LoraDelta::set_training(bool on) {
  a_->train(on);
  b_->train(on);
}

at::Tensor LoraDelta::forward(const at::Tensor& x) {
  auto h = x.to(at::kFloat);
  if (dropout_ > 0.0 && is_training())
    h = at::dropout(h, dropout_, /*train=*/true);
  auto y = at::linear(at::linear(h, a_->weight), b_->weight) * scaling_;  // [..., r] -> [..., out]
  return y.to(x.scalar_type());
}

at::Tensor LoraDelta::delta_weight() const {
  return at::matmul(b_->weight.detach(), a_->weight.detach()) * scaling_;  // [out, r]·[r, in]
}

}  // namespace motif::lora
