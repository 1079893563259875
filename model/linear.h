// y = x·Wᵀ (+ b) (+ delta(x)). The delta hook is where LoRA plugs in (lora/): the adapter's
// tensors are registered as children of this module (`q_proj.lora_A.weight`, as PEFT names them).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <memory>
#include <optional>

namespace motif::model {

// A delta that is exactly scaling·(x·Aᵀ)·Bᵀ on the fp32 input: its factors, so that several
// Linears reading one input can share the products (model/shared_input_linears.h).
struct LowRankFactors {
  at::Tensor a;  // [r, in]
  at::Tensor b;  // [out, r]
  double scaling = 1.0;
};

// Something added to a Linear's output, computed from its input (LoRA's scaling·B·A·dropout(x)).
class LinearDelta {
 public:
  virtual ~LinearDelta() = default;
  // The factors when the delta is a plain low-rank product right now (LoRA without active dropout).
  virtual std::optional<LowRankFactors> low_rank() const { return std::nullopt; }
  virtual at::Tensor forward(const at::Tensor& x) = 0;
  // y [N, out] += delta(x [N, in]), in place; y is the base output (nothing saved it for backward).
  virtual void add_to(at::Tensor& y, const at::Tensor& x) { y.add_(forward(x)); }
};

class LinearImpl : public torch::nn::Module {
 public:
  LinearImpl(int64_t in_features, int64_t out_features, bool bias, const at::TensorOptions& options);

  // x [..., in] -> [..., out]
  at::Tensor forward(const at::Tensor& x);

  void set_delta(std::shared_ptr<LinearDelta> delta) { delta_ = std::move(delta); }
  // Whether a product with an fp32 input runs on a GEMM kernel: oneDNN's fp32 one, or oneDNN's
  // bf16 GEMM for a frozen bf16 weight (otherwise the reference computation).
  bool fp32_input_on_gemm() const;
  const std::shared_ptr<LinearDelta>& delta() const { return delta_; }
  void pretty_print(std::ostream& stream) const override;

  int64_t in_features;
  int64_t out_features;
  at::Tensor weight;  // [out, in]
  at::Tensor bias;    // [out] or undefined

 private:
  std::shared_ptr<LinearDelta> delta_;
};
TORCH_MODULE(Linear);

// For long sessions (train/session.h frozen_weights_to_heap): each frozen Linear under
// `module` whose products run on a GEMM kernel (fp32_input_on_gemm) and whose weight is a view of
// a checkpoint's mapping gets a heap copy of it now, and the mapping's pages are handed back. The
// page cache backs a mapping with 4 KiB pages, the heap with 2 MiB ones (cli/huge_page_heap.h):
// at 7B the products on the mapped o_proj and down_proj ran 2–21% slower. A one-shot `score` or
// `rank` does not call it: there the copy into fresh memory costs more than scoring one group
// saves (docs/performance.md#huge-pages).
void copy_mapped_weights_to_heap(torch::nn::Module& module);

}  // namespace motif::model
