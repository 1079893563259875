#include "model/gradient_checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/custom_class.h>
#include <torch/torch.h>

namespace motif::model {
namespace {

// The recompute function travels in the autograd context as a registered custom class.
struct FnHolder : torch::CustomClassHolder {
  explicit FnHolder(std::function<at::Tensor(const at::Tensor&)> f) : fn(std::move(f)) {}
  std::function<at::Tensor(const at::Tensor&)> fn;
};
const auto kRegisterFnHolder = torch::class_<FnHolder>("motif", "CheckpointFn");

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

at::Tensor generator_state() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  return generator.get_state();
}

void set_generator_state(const at::Tensor& state) {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(state);
}

struct RestoreGeneratorOnExit {
  at::Tensor state;
  ~RestoreGeneratorOnExit() { set_generator_state(state); }
};

struct CheckpointFunction : public torch::autograd::Function<CheckpointFunction> {
  static at::Tensor forward(AutogradContext* ctx, at::Tensor x,
                            std::function<at::Tensor(const at::Tensor&)> fn) {
    ctx->saved_data["fn"] = c10::IValue(c10::make_intrusive<FnHolder>(std::move(fn)));
    ctx->save_for_backward({x});
    ctx->saved_data["rng"] = generator_state();
    at::NoGradGuard no_grad;
    return ctx->saved_data["fn"].toCustomClass<FnHolder>()->fn(x);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_out) {
    auto x = ctx->get_saved_variables()[0].detach().requires_grad_(true);
    auto fn = ctx->saved_data["fn"].toCustomClass<FnHolder>()->fn;
    const RestoreGeneratorOnExit continue_after{generator_state()};
    set_generator_state(ctx->saved_data["rng"].toTensor());
    at::Tensor y;
    {
      at::AutoGradMode enable(true);
      y = fn(x);
    }
    torch::autograd::backward({y}, {grad_out[0]});
    return {x.grad(), at::Tensor()};
  }
};

}  // namespace

at::Tensor checkpointed(std::function<at::Tensor(const at::Tensor&)> fn, const at::Tensor& x) {
  return CheckpointFunction::apply(x, std::move(fn));
}

}  // namespace motif::model
