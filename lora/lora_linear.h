// The LoRA branch of one Linear, as a model::LinearDelta (peft 0.10 `tuners/lora/layer.py`,
// spec §7.2): delta(x) = scaling · B(A(dropout(x))), A = lora_A.weight [r, in],
// B = lora_B.weight [out, r]. A and B are fp32 master weights whatever the base dtype: x is cast
// to fp32 for the branch and the result cast back to x's dtype. Dropout only in training mode
// (the lora_A module's is_training()), only on the branch input; the mask is kernels/dropout.h's
// counter-based one (a key drawn from ATen's generator per call), not at::dropout's Bernoulli
// stream, so masks differ from PyTorch's draw for draw while the distribution is the same.
//
// For scoring only, round_factors_to_bf16() replaces A and B by their bf16 roundings: the branch's
// two products then run on the bf16 GEMM as the frozen bf16 weights' do (the fp32 input rounded to
// bf16 at each product, products and sums in fp32, the result fp32), not the numbers training
// computed (docs/evaluation.md#bf16-lora-branch).
//
// For training, opt in (train.bf16_lora) with set_bf16_products(true): the masters stay fp32 and
// receive fp32 gradients, but every product of the branch — forward and backward — runs on the
// bf16 GEMM: both operands rounded to bf16 (the factors, the activations and the incoming
// gradient once each per call), products and sums in fp32, fp32 results. That is the
// precision of the reference recipe's bf16 training (LLaVA's DeepSpeed bf16 run holds the
// adapter in bf16 with fp32 optimizer masters), not the fp32 branch's numbers (docs/training.md#bf16-lora).
#pragma once

#include <cstdint>
#include <memory>

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include "model/linear.h"

namespace motif::lora {

// Holds one weight, registered as "<linear>.lora_A" / "<linear>.lora_B" (param "weight").
class LoraWeightImpl : public torch::nn::Module {
 public:
  LoraWeightImpl(int64_t rows, int64_t cols);
  at::Tensor weight;  // fp32
};

class LoraDelta : public model::LinearDelta {
 public:
  // Registers lora_A / lora_B as children of `base` (which must not have them yet).
  // A ~ kaiming_uniform(a=√5) = U(−1/√in, 1/√in) drawn from `seed`; B = 0.
  LoraDelta(model::LinearImpl& base, int64_t r, double scaling, double dropout, uint64_t seed);

  at::Tensor forward(const at::Tensor& x) override;  // x [..., in] -> [..., out] in x's dtype
  // y += scaling · (dropout(x)·Aᵀ)·Bᵀ, the second product accumulated into y (beta 1, alpha
  // scaling): no [N, out] temporaries for the product, the scaling and the sum; all GEMMs on one
  // BLAS thread (kernels/blas_threads.h). fp32 only; other dtypes add forward(x). The bf16
  // products (set_bf16_products, training) always take this path, whatever the kernel set.
  void add_to(at::Tensor& y, const at::Tensor& x) override;
  // A, B and the scaling, unless dropout is active (training with dropout > 0) or training runs
  // the bf16 products (they are add_to's alone).
  std::optional<model::LowRankFactors> low_rank() const override;
  // scaling · B·A [out, in] in fp32 (what merge adds to W).
  at::Tensor delta_weight() const;
  // A and B become their bf16 roundings (round to nearest even), frozen (no gradient); the fp32
  // masters are freed. For scoring sessions: a rounded branch cannot train or be saved as trained.
  void round_factors_to_bf16();
  bool factors_in_bf16() const { return a_->weight.scalar_type() == at::kBFloat16; }
  // In training mode, the branch's products on the bf16 GEMM (above); eval mode keeps the fp32
  // branch, the numbers scoring the saved adapter computes.
  void set_bf16_products(bool on) { bf16_products_ = on; }

  const at::Tensor& lora_A() const { return a_->weight; }

  const at::Tensor& lora_B() const { return b_->weight; }

  double scaling() const { return scaling_; }

  double dropout() const { return dropout_; }

  void set_training(bool on);

  bool is_training() const { return a_->is_training(); }

 private:
  at::Tensor branch_input(const at::Tensor& x) const;  // fp32 x, dropped out in training
  std::shared_ptr<LoraWeightImpl> a_, b_;
  double scaling_;
  double dropout_;
  bool bf16_products_ = false;
};

}  // namespace motif::lora
