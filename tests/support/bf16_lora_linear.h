// A frozen bf16 Linear with a LoRA branch (r 8, scaling 2, no dropout, a random B so the branch
// counts), for the tests of the bf16 LoRA branch: scoring's (A and B rounded) and training's
// (train.bf16_lora's bf16 products). Left in eval mode.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "lora/lora_linear.h"
#include "model/linear.h"

namespace motif::test {

struct Bf16LoraLinear {
  model::Linear linear{nullptr};
  std::shared_ptr<lora::LoraDelta> delta;
};

inline Bf16LoraLinear bf16_lora_linear(int64_t in, int64_t out, uint64_t seed) {
  model::Linear lin(in, out, /*has_bias=*/false, at::TensorOptions().dtype(at::kFloat));
  {
    at::NoGradGuard no_grad;
    lin->weight.normal_(0.0, 0.5);
    lin->weight.set_data(lin->weight.to(at::kBFloat16));
  }
  lin->weight.requires_grad_(false);
  auto delta = std::make_shared<lora::LoraDelta>(*lin, 8, 2.0, 0.0, seed);
  {
    at::NoGradGuard no_grad;
    delta->lora_B().normal_(0.0, 0.1);
  }
  lin->set_delta(delta);
  lin->eval();
  return {lin, delta};
}

}  // namespace motif::test
